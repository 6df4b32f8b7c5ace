"""Glide-path and flare guidance for the model-reference law (references (u, h)).

The law tracks the reference model's outputs y_m (first order, time
constant τ_m per channel: ẏ_m = (r − y_m)/τ_m).  The guidance feeds it

* speed: the approach speed u_app held (the trim's u);
* altitude, on the glide path: r_h = h_gs(x) + τ_m·ḣ_gs, with
  h_gs(x) = h_td + (x_aim − x)·tan|γ_gs| the c.g. path through the aiming
  point x_aim (h_td: the c.g. height with the main gear on the runway) and
  ḣ_gs = −V_g tan|γ_gs| its rate at the ground speed V_g; the lead τ_m·ḣ_gs
  cancels the reference model's lag on a ramp, so y_m lies on the path
  from the start (ẏ_m(0) = ḣ_gs: the aircraft, trimmed on the slope, and
  the reference model descend together).  Optionally it is faded in as
  1 − e^{−t/τ_fade} (``fade_s``), so that r(0) = y(0); the reference model
  then starts level while the aircraft descends, a tracking error the law
  answers with its largest commands.  Measured with the recipe's law (designed
  with its actuator lags) on the nominal landing, the 15 kt headwind and
  eight dispersed runs (single-run runtime, converged): the touchdown
  values are the same with and without the fade, and without it the
  elevator spends 0.1–1.3 % of the approach on a limit instead of up to
  3 %, with its largest command 33–470° from trim (with the fade: 111–915°,
  counted from zero, trim about −23°).
  The default is no fade; the law designed without the lags needed it (the
  step in r put the EPR at idle);
* the lead, more generally (``lead_s``, ``speed_lead_s``): r = r_path + L ḣ_c with
  L the frozen closed loop's ramp lag (:func:`tsdesign.lmi.analysis.ramp_lag`; the
  recipe's ``[landing] lead = "closed-loop"``).  τ_m alone puts y_m on the path,
  but the law lags y_m too: the 6-DOF recipe's law (γ 135 then) by 4.4 s more
  (L_hh = 9.4 s), so the aircraft flew 14.5 m above the glide path, and its
  speed-from-height coupling (L_uh = −0.83 s) left it 2.7 m/s slow — the two
  steady errors measured on the nominal landing, predicted by L to 0.1 m and
  0.03 m/s.  With L the speed reference is led as well, r_u = u_app + L_uh ḣ_c;
* the flare with this lead: the same exponential, its height raised (24 m in
  the recipe).  r_h = h + L_hh ḣ_c makes the law's steady rate equal ḣ_c (with
  τ_m alone it was about τ_m / L_hh of it: the aircraft floated on a runway
  falling away, 235 m longer per % of downhill slope in the 100-run campaign);
  the loop's transient lag is what the higher entry pays for;
* altitude, in the flare (below h_flare above h_td): the exponential flare
  ḣ_c = −(h − h_td + h_off)/τ_f with h_off = τ_f·ḣ_td (touchdown sink rate
  ḣ_td) and τ_f chosen so that ḣ_c meets the glide path's rate at h_flare
  (continuous entry); r_h = h + τ_m·ḣ_c.  The glide-path error at the
  entry is dropped there (a step in r_h by that error).  Blending it out
  over the upper half of the flare instead was tried, with the law designed
  without the actuator lags, and measured worse: the nominal landing's sink
  rate 0.76 against 0.67 m/s, 15 kt of headwind 3.03 against 1.61 m/s.

Positions: x along the runway axis (north), 0 at the threshold, negative on
the approach; heights above the threshold (SI).  A path is the loop's
references block for R runs at once: every field a float (one run, or the same
for every run) or an array (R,) (:meth:`GlidePath.of` stacks runs' paths), and
r(t (R,), X (R, n)) reads the plant's states by name (``state_names``).  A sloped runway (``runway_slope``
s, its surface at h = s·x, the terrain before the threshold taken as its plane
extended) moves the glide path up by s·x_aim and the flare's heights to the
runway below the c.g., h − s·x (a radio altimeter's reading).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..aircraft.a310_longitudinal import A310_APPROACH_STATES
from ..aircraft.a310_runway import A310_RUNWAY_APPROACH_STATES
from ..errors import InvalidInput
from ..sim.references import StateReference
from .wind_profile import log_profile_factor

__all__ = ["GlidePath", "RunwayPath", "crab_fraction", "north_speed"]


class _Floats:
    """The functions :meth:`GlidePath.references` uses, for one state in plain floats (``xp``):
    libm's (``math``), which the single-run runtime has always flown (numpy's SIMD tan, exp and
    arcsin differ from them in the last bit for a few inputs in a hundred), and the branches
    as ``if``s."""

    tan, exp, sin, arcsin = staticmethod(math.tan), staticmethod(math.exp), staticmethod(math.sin), \
        staticmethod(math.asin)
    maximum = staticmethod(max)
    minimum = staticmethod(min)
    sqrt, cos = staticmethod(math.sqrt), staticmethod(math.cos)

    @staticmethod
    def where(c, a, b):
        return a if c else b

    @staticmethod
    def any(v) -> bool:
        return bool(v)


def _column(state_names: tuple[str, ...], name: str) -> int:
    try:
        return state_names.index(name)
    except ValueError:
        raise InvalidInput(f"the guidance reads the state {name!r}, which the plant's states {state_names} "
                           "do not have") from None


_FLAGS = ("wind_shear", "build_up")  # the paths' boolean fields


def _build_up_crab(path, above, xp=np):
    """(sin ψ_c, W_N(H), W_E(H)) of the build-up (GlidePath's fields) at c.g. heights ``above``
    the touchdown height: the crab that keeps the track on the axis in the crosswind built up."""
    h0 = path.build_up_start_m
    s = xp.minimum(1.0, ((above - h0) / (h0 - 15.0)) ** 2)
    wn = path.build_up_north_m_s * (1.6 - 0.6 * s)
    we = path.build_up_east_m_s * s
    return -we / path.build_up_airspeed_m_s, wn, we


@dataclass
class GlidePath(StateReference):
    """r(t, X) = (u_ref, h_ref) for plane-of-symmetry states X (R, n) with u, w, θ, h and x
    among ``state_names`` (module docstring); each field a float or one value per run (R,)."""

    u_approach_m_s: float
    glide_slope_rad: float          # negative: descending
    aim_point_m: float              # x of the glide path's runway intercept (GPIP), past the threshold
    touchdown_cg_height_m: float    # c.g. height with the main gear on the runway
    lead_s: float                   # L_hh: the height reference led by this times the commanded vertical rate
    flare_height_m: float = 12.0    # c.g. height above h_td where the flare starts
    touchdown_sink_m_s: float = 0.6
    speed_lead_s: float = 0.0       # L_uh: the speed reference led by this times the commanded vertical rate
    fade_s: float = 0.0             # the lead faded in as 1 - exp(-t / fade_s); 0: applied from the start
    runway_slope: float = 0.0       # dh/dx of the runway (uphill positive): heights in the flare count from it
    # the mean wind's logarithmic profile (wind_profile.py): with wind_shear the speed reference holds the
    # start trim's airspeed, r_u += shear_speed_m_s (W(h)/W_ref - shear_start_factor), where shear_speed_m_s
    # is the body-x component of the reference mean wind at the trim's attitude and shear_start_factor
    # W(h0)/W_ref; the 6-DOF path's crab follows the wind too (RunwayPath)
    wind_shear: bool = False
    shear_start_factor: float = 1.0
    shear_speed_m_s: float = 0.0
    # the benchmark's mean-wind build-up (wind_profile.CalcBuildUp, eq. (2)): with build_up the speed reference
    # holds the start trim's airspeed as the wind at the aircraft builds up, r_u += cos(theta0) [cos psi_c W_N(H)
    # + sin psi_c W_E(H)] less its start value, with the crab sin psi_c = -W_E(H) / build_up_airspeed_m_s
    # (the trim's V_a cos gamma), W_N33, W_E33 the 33-ft winds and H0 the start's gear height
    build_up: bool = False
    build_up_start_m: float = 300.0
    build_up_north_m_s: float = 0.0
    build_up_east_m_s: float = 0.0
    build_up_cos_theta: float = 1.0
    build_up_airspeed_m_s: float = 70.0
    state_names: tuple[str, ...] = A310_APPROACH_STATES.names

    uses_state = True

    def __post_init__(self) -> None:
        gs = np.asarray(self.glide_slope_rad, dtype=float)
        if not np.all((-math.radians(10.0) < gs) & (gs < 0.0)):
            raise InvalidInput(f"glide_slope_rad must be in (-10 deg, 0), got {np.degrees(gs)} deg")
        if not (np.all(np.asarray(self.flare_height_m) > 0) and np.all(np.asarray(self.touchdown_sink_m_s) > 0)):
            raise InvalidInput("flare_height_m and touchdown_sink_m_s must be > 0")
        fs = np.asarray(self.fade_s, dtype=float)
        if not np.all(np.isfinite(fs) & (fs >= 0)):
            raise InvalidInput(f"fade_s must be a number of seconds >= 0, got {self.fade_s!r}")
        self.state_names = tuple(self.state_names)
        self._columns()

    def _columns(self) -> None:
        names = self.state_names
        self._iu, self._iw, self._ith, self._ih, self._ix = (_column(names, k) for k in ("u", "w", "theta", "h", "x"))

    @classmethod
    def of(cls, paths: list[GlidePath]) -> GlidePath:
        """The paths of R runs as one (every field an array (R,))."""
        names = {p.state_names for p in paths}
        if len(names) != 1:
            raise InvalidInput(f"{cls.__name__}.of: every run's path must read the same states, got {sorted(names)}")
        vals = {f.name: np.array([getattr(p, f.name) for p in paths], dtype=bool if f.name in _FLAGS else float)
                for f in fields(cls) if f.name != "state_names"}
        return cls(**vals, state_names=names.pop())

    @property
    def time_varying(self) -> bool:
        """Whether r depends on t itself (only through the fade): ROS2 then carries ∂r/∂t."""
        return bool(np.any(np.asarray(self.fade_s) > 0))

    def take(self, idx: np.ndarray) -> GlidePath:
        """The paths of runs ``idx``: array fields indexed; a float field is every run's."""
        vals = {f.name: (v[idx] if isinstance(v := getattr(self, f.name), np.ndarray) else v) for f in fields(self)}
        return type(self)(**vals)

    def as_rows(self, runs: int, names: tuple[str, ...]) -> np.ndarray:
        """The fields ``names`` of ``runs`` runs as an array (runs, len(names)) (floats broadcast;
        the compiled landing loop's packing)."""
        return np.stack([np.broadcast_to(np.asarray(getattr(self, k), float), (runs,)) for k in names], axis=1)

    def path_height(self, x_m):
        """h_gs(x): the c.g. glide path, through the c.g. touchdown height over the aiming
        point on the (sloped) runway."""
        return (self.touchdown_cg_height_m + self.runway_slope * self.aim_point_m
                + (self.aim_point_m - x_m) * np.tan(-np.asarray(self.glide_slope_rad)))

    def height_above_runway(self, h, xpos):
        """The c.g. height above its touchdown height over the (sloped) runway below it, h − h_td − s·x
        (a radio altimeter's reading): the flare and the decrab switch on it (floats or arrays)."""
        return h - self.touchdown_cg_height_m - self.runway_slope * xpos

    def flare_time_constant(self, ground_speed_m_s):
        """τ_f: the flare's sink rate relative to the runway meets the glide path's at the
        flare height (the path closes on a runway of slope s at V_g (tan|γ| + s))."""
        path_rate = ground_speed_m_s * (np.tan(-np.asarray(self.glide_slope_rad)) + self.runway_slope)
        return self.flare_height_m / np.maximum(path_rate - self.touchdown_sink_m_s, 0.1)

    def height_reference(self, t, h, xpos, vg):
        """r_h at time t, c.g. height h, along-track position xpos and ground speed vg along the runway.
        In the flare the height counts from the runway below the c.g. (h − s·x, a radio
        altimeter's) and the commanded rate is the exponential flare's plus the runway's rise s·V_g."""
        return self.references(t, h, xpos, vg)[1]

    def references(self, t, h, xpos, vg, xp=np):
        """(r_u, r_h) of every run, each (R,): :meth:`height_reference`'s r_h, and
        r_u = u_app + L_uh·ḣ_c — the speed reference led by ``speed_lead_s`` times the
        commanded vertical rate ḣ_c (the glide path's, faded like the height's lead, or the
        flare's), which cancels the law's steady speed error on a descent
        (:func:`tsdesign.lmi.analysis.ramp_lag`).  ``xp``: numpy for arrays, or the plain-float
        functions for one state (:meth:`single`): one formula for both."""
        slope, rs = xp.tan(-self.glide_slope_rad), self.runway_slope
        above = self.height_above_runway(h, xpos)
        fs = self.fade_s
        fade = xp.where(fs > 0, 1.0 - xp.exp(-t / xp.where(fs > 0, fs, 1.0)), 1.0)
        tau = self.flare_height_m / xp.maximum(vg * (slope + rs) - self.touchdown_sink_m_s, 0.1)
        on_path = above > self.flare_height_m
        fade = xp.where(on_path, fade, 1.0)  # the flare's lead is not faded
        rate = xp.where(on_path, -vg * slope, rs * vg - (above + tau * self.touchdown_sink_m_s) / tau)
        base = xp.where(on_path, self.touchdown_cg_height_m + rs * self.aim_point_m
                        + (self.aim_point_m - xpos) * slope, h)
        r_u = self.u_approach_m_s + fade * self.speed_lead_s * rate
        if xp.any(self.wind_shear):
            r_u = r_u + xp.where(self.wind_shear, self.shear_speed_m_s * (log_profile_factor(h - rs * xpos)
                                                                          - self.shear_start_factor), 0.0)
        if xp.any(self.build_up):
            sp, wn, we = _build_up_crab(self, above, xp)
            body = self.build_up_cos_theta * (xp.sqrt(1.0 - sp * sp) * wn + sp * we)
            r_u = r_u + xp.where(self.build_up, body - self.build_up_cos_theta * 1.6 * self.build_up_north_m_s, 0.0)
        return r_u, base + fade * self.lead_s * rate

    def single(self, t: float, x: np.ndarray) -> np.ndarray:
        """r (2,) of one run's path at one state x (n,) in plain floats (the loop's single-run path)."""
        u, w, theta, h, xpos = (float(x[i]) for i in (self._iu, self._iw, self._ith, self._ih, self._ix))
        vg = u * math.cos(theta) + w * math.sin(theta)
        return np.array(self.references(t, h, xpos, vg, xp=_Floats))

    def __call__(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """r (R, 2) at times t (R,) and states x (R, n); one state x (n,) at a time t gives r (2,)."""
        if np.ndim(x) == 1:
            return self(np.atleast_1d(np.asarray(t, float)), np.asarray(x, float)[None])[0]
        u, w, theta, h, xpos = x[:, self._iu], x[:, self._iw], x[:, self._ith], x[:, self._ih], x[:, self._ix]
        vg = u * np.cos(theta) + w * np.sin(theta)  # ground speed along the runway (wings level)
        return np.stack(self.references(t, h, xpos, vg), axis=1)


def north_speed(x: np.ndarray, state_names: tuple[str, ...] = A310_RUNWAY_APPROACH_STATES.names) -> np.ndarray:
    """Ground speed along the runway axis (north) of 6-DOF runway-frame state(s) x (…, n), read by
    ``state_names``: the first row of R_{b->v} applied to (u, v, w)."""
    u, v, w, phi, theta, psi = (x[..., _column(tuple(state_names), k)] for k in ("u", "v", "w", "phi", "theta", "psi"))
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w


def crab_fraction(above, decrab_height_m):
    """The share of the crab kept in ψ_ref at ``above`` metres of c.g. height above the
    touchdown height: 1 above ``decrab_height_m``, falling linearly with height to 0 at
    half of it; 1 everywhere for a decrab height of 0 (floats or arrays, broadcast)."""
    dh = np.asarray(decrab_height_m, dtype=float)
    return np.where(dh > 0, np.clip(2.0 * np.asarray(above) / np.where(dh > 0, dh, 1.0) - 1.0, 0.0, 1.0), 1.0)


@dataclass
class RunwayPath(GlidePath):
    """The 6-DOF approach's guidance: r(t, X) = (u_ref, h_ref, y_ref, ψ_ref) for runway-frame
    states X (R, n) with u, v, w, φ, θ, ψ, h, y and x among ``state_names``.

    * u and h: :class:`GlidePath`'s, with the ground speed along the runway;
    * localizer: y_ref = 0, the centreline;
    * heading: the crab angle ``crab_rad`` (the heading that keeps the track on the
      axis with the sideslip at zero, from the mean wind the aircraft knows) down to
      ``decrab_height_m`` of c.g. height above its touchdown height, then linearly in
      height to 0 at half of it — the decrab: holding y on the centreline with the
      nose on the axis takes the wing into the wind (a sideslip).  A step in ψ_ref
      instead was measured to drive the aileron to 55° and the bank to 9° (the
      law's feed-forward passes the step straight to the surfaces).  With
      ``wind_shear`` the crab is the start's, ``crab_rad``, scaled with the crosswind's
      profile: sin ψ_c(h) = sin(crab_rad) · W(h)/W(h0) (wind_profile.py, eq. (1))."""

    crab_rad: float = 0.0
    decrab_height_m: float = 6.0
    state_names: tuple[str, ...] = A310_RUNWAY_APPROACH_STATES.names

    def __post_init__(self) -> None:
        super().__post_init__()
        dh = np.asarray(self.decrab_height_m, dtype=float)
        if not np.all(np.isfinite(dh) & (dh >= 0)):
            raise InvalidInput(f"decrab_height_m must be a number >= 0, got {self.decrab_height_m!r}")
        if not np.all(np.abs(np.asarray(self.crab_rad)) < math.radians(30.0)):
            raise InvalidInput(f"crab_rad must be within +-30 deg, got {np.degrees(self.crab_rad)} deg")

    def _columns(self) -> None:
        super()._columns()
        _column(self.state_names, "y")
        for k in ("v", "phi", "psi"):
            _column(self.state_names, k)

    def crab_fraction(self, above):
        """:func:`crab_fraction` of this path's ``decrab_height_m``."""
        return crab_fraction(above, self.decrab_height_m)

    def _heading(self, h, xpos, xp=np):
        """ψ_ref: the crab (following the crosswind's profile with ``wind_shear``), decrabbed."""
        above = self.height_above_runway(h, xpos)
        crab = self.crab_rad
        if xp.any(self.wind_shear):
            crab = xp.where(self.wind_shear, xp.arcsin(xp.sin(crab) * log_profile_factor(h - self.runway_slope * xpos)
                                                       / self.shear_start_factor), crab)
        if xp.any(self.build_up):
            crab = xp.where(self.build_up, xp.arcsin(_build_up_crab(self, above, xp)[0]), crab)
        return crab * crab_fraction(above, self.decrab_height_m)

    def single(self, t: float, x: np.ndarray) -> np.ndarray:
        """r (4,) of one run's path at one state x (n,) in plain floats (the loop's single-run path)."""
        h, xpos = float(x[self._ih]), float(x[self._ix])
        vg = float(north_speed(np.asarray(x, dtype=float), self.state_names))
        return np.array([*self.references(t, h, xpos, vg, xp=_Floats), 0.0, float(self._heading(h, xpos, _Floats))])

    def __call__(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """r (R, 4) at times t (R,) and states x (R, n); one state x (n,) at a time t gives r (4,)."""
        if np.ndim(x) == 1:
            return self(np.atleast_1d(np.asarray(t, float)), np.asarray(x, float)[None])[0]
        h, xpos = x[:, self._ih], x[:, self._ix]
        r_u, r_h = self.references(t, h, xpos, north_speed(x, self.state_names))
        return np.stack([r_u, r_h, 0.0 * h, self._heading(h, xpos)], axis=1)
