"""ILS deviations with beam noise, and the positions an autoland derives from them
(docs/a310_benchmark.md §6).

Geometry, in the runway frame of :mod:`.guidance` (x along the runway from the
threshold, y to the right, h the c.g. height above the runway):

* **localizer**: the antenna on the centreline at ``localizer_x_m`` past the
  threshold (beyond the stop end); the deviation ε_L = atan2(y, x_L − x), and
  the receiver's current i_L = S_L ε_L + n_L(t) in µA, with S_L set so that
  150 µA (DDM 0.155, full scale) is reached ``half_width_at_threshold_m`` from
  the centreline at the threshold (ICAO Annex 10 Vol. I: 105 m for a precision
  approach localizer);
* **glide slope**: the path of the guidance through the c.g. touchdown height at
  the aiming point, h_gs(x) = h_td + (x_aim − x) tan|γ_gs|; the elevation seen
  from (x_aim, h_td), θ = atan2(h − h_td, x_aim − x), the deviation
  ε_G = θ − |γ_gs|, and i_G = S_G ε_G + n_G(t) with 75 µA (DDM 0.0875) at
  0.12 |γ_gs| (Annex 10's displacement sensitivity for Category III).

The autoland converts the currents back with the known distances (DME):
y_seen = (x_L − x) tan(i_L / S_L) and h_seen = h_td + (x_aim − x) tan(|γ_gs| + i_G / S_G),
so without noise it sees the true y and h exactly (a test checks it).  Near
the ground the glide slope's height gives way to the radio altimeter (the true
height, noise-free here): h_seen = h + w·(h_gs,seen − h) with w falling
linearly from 1 at twice the flare height to 0 at the flare height (above h_td).

Noise: n_L and n_G are first-order Gauss–Markov processes in distance along the
approach (AGARD-R-632, 1975: correlation lengths 130 m for the localizer and
85 m for the glide slope, standard deviations up to 15 µA), sampled in time at
the run's ground speed like the turbulence (:func:`~.turbulence.gauss_markov`),
each run from its own stream.

The benchmark's ILS ([CALC] §3; :meth:`ILSReceiver.calc`): first-order noise
in *time* (τ = 0.5 s) of σ = 2.5 µA on the localizer and 10 µA on the glide
slope, plus the run's LOC displacement as a constant bias on the localizer,
and the calibrations 1 µA of LOC = 0.7 m at the threshold (the Annex 10 width
above: 105 m / 150 µA) and 625 µA of glide = 1°.

Complementary filter (``filter_s`` = τ_c > 0): an autoland does not feed raw
beam deviations to its law; it blends them with inertial data, p̂' = v_inertial
+ (p_ILS − p̂)/τ_c.  With an error-free inertial velocity the estimate is the
true position plus the ILS error passed through 1/(1 + τ_c s), so the filter is
modelled exactly by filtering the noise currents (to first order in the
deviation angles, where the conversion to metres is linear):
:func:`complementary_filtered`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .turbulence import gauss_markov, interpolate_cell, stack_held

__all__ = ["CALC_GLIDE_UA_PER_DEG", "CALC_ILS_SIGMA_UA", "CALC_ILS_TIME_CONSTANT_S", "LOCALIZER_FULL_SCALE_UA",
           "GLIDE_SLOPE_SENSITIVITY_UA", "NOISE_LENGTHS_M", "GlideFromDeviation", "ILSReceiver",
           "complementary_filtered"]

LOCALIZER_FULL_SCALE_UA = 150.0   # DDM 0.155
GLIDE_SLOPE_SENSITIVITY_UA = 75.0  # DDM 0.0875, reached at 0.12 |gamma_gs| off the path
NOISE_LENGTHS_M = (130.0, 85.0)   # AGARD-R-632: localizer, glide slope
CALC_ILS_SIGMA_UA = (2.5, 10.0)   # [CALC] §3: localizer, glide slope
CALC_ILS_TIME_CONSTANT_S = 0.5
CALC_GLIDE_UA_PER_DEG = 625.0     # [CALC] §3: 625 uA of glide deviation = 1 deg


def complementary_filtered(n: np.ndarray, dt_s: float, tau_s: float) -> np.ndarray:
    """Samples (K + 1, ...) of 1/(1 + τs) applied to the signal linear between the
    samples ``n`` (K + 1, ...), started settled (y₀ = n₀): exactly, per step,
    y₊ = a y + (1 − a) n_k + (n_{k+1} − n_k)(1 − (τ/Δt)(1 − a)), a = e^{−Δt/τ};
    τ = 0 returns ``n``."""
    n = np.asarray(n, dtype=float)
    if tau_s == 0:
        return n
    a = math.exp(-dt_s / tau_s)
    c = 1.0 - (tau_s / dt_s) * (1.0 - a)
    y = np.empty_like(n)
    y[0] = n[0]
    for k in range(n.shape[0] - 1):
        y[k + 1] = a * y[k] + (1.0 - a) * n[k] + c * (n[k + 1] - n[k])
    return y


@dataclass(frozen=True)
class ILSReceiver:
    """The sensed states of R runs (the loop's sensor block): ``receiver(t (R,), X (R, n)) ->
    X_seen`` with h and y replaced by the ILS-derived positions (module docstring).  Every
    geometry field is a float (one run, or the same for every run) or an array (R,);
    ``noise_ua`` (S, K + 1, 2) holds the localizer and glide-slope noise series, µA every
    ``dt_s``, each held after its last sample, run i reading series ``rows[i]`` (None: i);
    the plant's state layout is given by ``h_index``, ``x_index`` and ``y_index`` (None: no
    lateral axis)."""

    aim_point_m: float
    glide_slope_rad: float
    touchdown_cg_height_m: float
    flare_height_m: float
    noise_ua: np.ndarray          # (S, K + 1, 2): localizer, glide slope samples every dt_s, µA
    dt_s: float
    h_index: int
    x_index: int
    y_index: int | None = None
    runway_slope: float = 0.0      # the glide path's reference point rises s·x_aim; the blend's height is h − s·x
    localizer_x_m: float = 3300.0  # 300 m beyond the stop end of a 3000 m runway (assumed)
    half_width_at_threshold_m: float = 105.0
    rows: np.ndarray | None = None  # (R,) int: run i's noise series
    glide_sensitivity_ua_per_deg: float = 0.0  # S_G in uA/deg; 0: Annex 10's (75 uA at 0.12 |gamma_gs|)
    # False: the law reads h from an altimeter (h passes unchanged) and the glide deviation reaches the
    # guidance instead (:class:`GlideFromDeviation`, landing.glide_reference = "deviation")
    senses_h: bool = True

    time_varying = True

    @classmethod
    def calc(cls, *, seed: int, duration_s: float, dt_s: float, loc_bias_ua: float = 0.0, filter_s: float = 0.0,
             **geometry) -> ILSReceiver:
        """A run's receiver with the benchmark's noise (module docstring), from ``seed``, the
        run's LOC displacement ``loc_bias_ua`` added to the localizer current, seen through the
        complementary filter of time constant ``filter_s`` (0: raw; the bias passes it unchanged)."""
        if not (math.isfinite(filter_s) and filter_s >= 0):
            raise InvalidInput(f"ILS complementary filter: a time constant >= 0 s expected, got {filter_s!r}")
        if not (duration_s > 0 and dt_s > 0):
            raise InvalidInput("ILS noise: duration_s and dt_s must be > 0")
        if not (math.isfinite(loc_bias_ua) and abs(loc_bias_ua) <= 150.0):
            raise InvalidInput(f"ILS: the LOC displacement must be a number of uA within +-150, got {loc_bias_ua!r}")
        K = math.ceil(duration_s / dt_s - 1e-9)
        xi = np.random.default_rng([seed, 1]).standard_normal((2, K + 1))
        a = np.full(K, math.exp(-dt_s / CALC_ILS_TIME_CONSTANT_S))
        noise = np.stack([sd * gauss_markov(a, e) for sd, e in zip(CALC_ILS_SIGMA_UA, xi, strict=True)], axis=1)
        noise[:, 0] += loc_bias_ua
        return cls(noise_ua=complementary_filtered(noise, dt_s, filter_s)[None], dt_s=dt_s,
                   glide_sensitivity_ua_per_deg=CALC_GLIDE_UA_PER_DEG, **geometry)

    @classmethod
    def along_approach(cls, *, seed: int, sigma_ua: tuple[float, float], duration_s: float, dt_s: float,
                       ground_speed_m_s: float, filter_s: float = 0.0, **geometry) -> ILSReceiver:
        """A run's receiver with its noise drawn from ``seed``: standard deviations
        ``sigma_ua`` (localizer, glide slope) in µA, correlation times
        :data:`NOISE_LENGTHS_M` / ground speed, seen through the complementary filter
        of time constant ``filter_s`` (0: raw); ``geometry``: the remaining fields."""
        if not (len(sigma_ua) == 2 and all(math.isfinite(v) and v >= 0 for v in sigma_ua)):
            raise InvalidInput(f"ILS noise: two standard deviations >= 0 in uA expected, got {sigma_ua!r}")
        if not (math.isfinite(filter_s) and filter_s >= 0):
            raise InvalidInput(f"ILS complementary filter: a time constant >= 0 s expected, got {filter_s!r}")
        if not (duration_s > 0 and dt_s > 0 and ground_speed_m_s > 0):
            raise InvalidInput("ILS noise: duration_s, dt_s and ground_speed_m_s must be > 0")
        K = math.ceil(duration_s / dt_s - 1e-9)
        rng = np.random.default_rng([seed, 1])  # not the turbulence's stream (default_rng(seed))
        xi = rng.standard_normal((2, K + 1))
        noise = np.stack([s * gauss_markov(np.full(K, math.exp(-dt_s * ground_speed_m_s / L)), e)
                          for s, L, e in zip(sigma_ua, NOISE_LENGTHS_M, xi, strict=True)], axis=1)
        return cls(noise_ua=complementary_filtered(noise, dt_s, filter_s)[None], dt_s=dt_s, **geometry)

    @classmethod
    def of(cls, receivers: list[ILSReceiver]) -> ILSReceiver:
        """R runs' receivers (one run each) as one (arrays (R,); noise held after each run's last sample)."""
        r0 = receivers[0]
        shared = ("dt_s", "h_index", "x_index", "y_index", "senses_h")
        for name in shared:
            if any(getattr(r, name) != getattr(r0, name) for r in receivers):
                raise InvalidInput(f"ILSReceiver.of: every run must share {name}")
        noise = stack_held([r.noise_ua[i] for r in receivers for i in r.series()])
        arrays = {f.name: np.array([getattr(r, f.name) for r in receivers], dtype=float) for f in fields(cls)
                  if f.name not in ("noise_ua", "rows", *shared)}
        return replace(r0, noise_ua=noise, rows=None, **arrays)

    def series(self) -> np.ndarray:
        """(R,) int: the noise series each run reads."""
        return np.arange(self.noise_ua.shape[0]) if self.rows is None else self.rows

    def take(self, idx: np.ndarray) -> ILSReceiver:
        """The receivers of runs ``idx`` (the noise series shared, their rows indexed)."""
        idx = np.asarray(idx)
        arrays = {f.name: getattr(self, f.name)[idx] for f in fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray) and f.name not in ("noise_ua", "rows")}
        return replace(self, rows=self.series()[idx], **arrays)

    @property
    def localizer_sensitivity_ua_per_rad(self):
        """S_L: full scale at the half width at the threshold."""
        return LOCALIZER_FULL_SCALE_UA / np.arctan(self.half_width_at_threshold_m / self.localizer_x_m)

    @property
    def glide_slope_sensitivity_ua_per_rad(self):
        """S_G: ``glide_sensitivity_ua_per_deg`` where set (the benchmark's 625 µA/°), else 75 µA at 0.12 |γ_gs|."""
        annex = GLIDE_SLOPE_SENSITIVITY_UA / (0.12 * np.abs(self.glide_slope_rad))
        return np.where(np.asarray(self.glide_sensitivity_ua_per_deg) > 0,
                        np.asarray(self.glide_sensitivity_ua_per_deg) * 180.0 / math.pi, annex)

    @property
    def reference_height_m(self):
        """The c.g. height the glide path passes over the aiming point: h_td + s·x_aim."""
        return self.touchdown_cg_height_m + self.runway_slope * self.aim_point_m

    @staticmethod
    def _rows(t, x) -> tuple[np.ndarray, np.ndarray, bool]:
        """(t (R,), x (R, n), whether one state was given): a single state x (n,) at a time t is
        one row; a scalar t is every row's time."""
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        X = x[None] if single else x
        return np.broadcast_to(np.asarray(t, dtype=float), (X.shape[0],)), X, single

    def noise_at(self, t) -> np.ndarray:
        """(n_L, n_G) in µA of every run at t (R,): (R, 2); at a scalar t: (2,) (one run)."""
        if np.ndim(t) == 0:
            return self.noise_at(np.array([float(t)]))[0]
        t = np.asarray(t, dtype=float)
        N = self.noise_ua
        k, a = interpolate_cell(t, self.dt_s, N.shape[1])
        rows = self.series()
        return (1.0 - a)[:, None] * N[rows, k] + a[:, None] * N[rows, k + 1]

    def currents_ua(self, t, x) -> tuple[np.ndarray, np.ndarray]:
        """(i_L, i_G): the receivers' localizer and glide-slope currents in µA (positive:
        right of the centreline, above the path) at t (R,) and states x (R, n) (floats for one
        state x (n,)); i_L is 0 without a lateral axis."""
        t, x, single = self._rows(t, x)
        if single:
            i_l, i_g = self.currents_ua(t, x)
            return i_l[0], i_g[0]
        n = self.noise_at(t)
        h, xp = x[..., self.h_index], x[..., self.x_index]
        theta = np.arctan2(h - self.reference_height_m, self.aim_point_m - xp)
        i_g = self.glide_slope_sensitivity_ua_per_rad * (theta - np.abs(self.glide_slope_rad)) + n[..., 1]
        if self.y_index is None:
            return 0.0 * i_g, i_g
        eps = np.arctan2(x[..., self.y_index], self.localizer_x_m - xp)
        return self.localizer_sensitivity_ua_per_rad * eps + n[..., 0], i_g

    def _lateral_m(self, i_l, xp):
        """y [m] of the localizer current i_L at the along-track position xp (the distance to the antenna)."""
        return (self.localizer_x_m - xp) * np.tan(i_l / self.localizer_sensitivity_ua_per_rad)

    def deviations_m(self, t, x) -> tuple[np.ndarray, np.ndarray]:
        """(ΔY, ΔZ) [m] at t (R,) and states x (R, n): the currents converted back with the distances —
        the lateral deviation, and the height above the glide path at the aircraft's distance (the raw
        glide deviation, without the radio altimeter's blend of :meth:`__call__`)."""
        i_l, i_g = self.currents_ua(t, x)
        xp = np.asarray(x, dtype=float)[..., self.x_index]
        gs = np.abs(self.glide_slope_rad)
        dz = (self.aim_point_m - xp) * (np.tan(gs + i_g / self.glide_slope_sensitivity_ua_per_rad) - np.tan(gs))
        return (0.0 * dz if self.y_index is None else self._lateral_m(i_l, xp)), dz

    def __call__(self, t, x) -> np.ndarray:
        """The sensed states (R, n) at t (R,) and states x (R, n); one state x (n,) gives (n,)
        (with ``senses_h`` False, h passes unchanged: the law reads an altimeter)."""
        t, x, single = self._rows(t, x)
        if single:
            return self(t, x)[0]
        i_l, i_g = self.currents_ua(t, x)
        out = x.copy()
        h, xp = x[..., self.h_index], x[..., self.x_index]
        d_g = self.aim_point_m - xp
        h_gs = self.reference_height_m + d_g * np.tan(np.abs(self.glide_slope_rad)
                                                     + i_g / self.glide_slope_sensitivity_ua_per_rad)
        above = h - self.touchdown_cg_height_m - self.runway_slope * xp
        w = np.clip((above - self.flare_height_m) / self.flare_height_m, 0.0, 1.0) * (d_g > 1.0)
        if self.senses_h:
            out[..., self.h_index] = h + w * (h_gs - h)
        if self.y_index is not None:
            out[..., self.y_index] = self._lateral_m(i_l, xp)
        return out


@dataclass(frozen=True)
class GlideFromDeviation:
    """A glide path's references (``path``: a :class:`~.guidance.GlidePath` or
    :class:`~.guidance.RunwayPath`, the loop's references block) with the beam's height taken from
    the measured glide deviation: on the glide path (above the flare height) r_h's base h_gs(x)
    becomes h − ΔZ, the altimeter's height less the ILS receiver's deviation (:meth:`ILSReceiver.
    deviations_m`, with its noise), the path's lead kept; in the flare r_h is the path's (it reads the
    height above the runway).  So the glide deviation's noise reaches the law through its reference
    (the reference model, the feed-forward) instead of through its state gain on h, the way a
    classical glide coupler takes it; h itself is read from the altimeter (``ils.senses_h`` False).
    The altimeter's own error is not modelled (a bias would cancel in h − r_h on the path)."""

    path: Any
    ils: ILSReceiver

    time_varying = True

    def __call__(self, t, x) -> np.ndarray:
        r = np.array(self.path(t, x), dtype=float, copy=True)
        x = np.asarray(x, dtype=float)
        h, xp = x[..., self.ils.h_index], x[..., self.ils.x_index]
        _, dz = self.ils.deviations_m(t, x)
        p = self.path
        on_path = p.height_above_runway(h, xp) > p.flare_height_m  # the path's own switch
        base = p.path_height(xp)
        r[..., 1] = np.where(on_path, (h - dz) + (r[..., 1] - base), r[..., 1])
        return r

    def take(self, idx: np.ndarray) -> GlideFromDeviation:
        return GlideFromDeviation(self.path.take(idx), self.ils.take(idx))
