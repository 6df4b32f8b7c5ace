"""The mean wind's variation with height: the logarithmic wind-shear profile.

CALC's Monte Carlo dispersions give the mean wind *at 33 ft* (10.06 m) above
the runway (Biannic & Boada-Bauxell 2016, Table 5).  Near the ground the mean
wind grows with height; MIL-F-8785C (1980, §3.7.3.3; MIL-HDBK-1797 keeps it)
models it with the logarithmic profile of a neutral surface layer,

    W(h) = W_ref · ln(h / z0) / ln(h_ref / z0),   3 ft ≤ h ≤ 1000 ft,   (1)

with the roughness length z0 = 0.15 ft (0.0457 m) for the terminal flight
phases (Category C: approach and landing; 2 ft for the others).  The
military specification references the wind at 20 ft; CALC's dispersion is at
33 ft, so h_ref = 10.06 m here and W(h_ref) = W_ref.  Outside the formula's
range the profile is held at its end values (docs/a310_benchmark.md §6).
Over the approach, W(300 m) = 1.63 W_ref: a 15 kt wind at 33 ft is 24.4 kt at
the start of the approach and 13.1 kt at 5 m, the c.g. height at touchdown.

The direction is the reference wind's at every height (no veer), and the
vertical component is zero.  ``h`` is the c.g. height above the runway's
surface below the c.g., h − s·x on a runway of slope s (the terrain before
the threshold taken as the runway's plane extended, as for the flare).

What the profile changes in a landing (tsdesign.landing.flight; recipe
``[landing] wind_profile = "log"``): the flight model's wind gets
:meth:`WindShear.increment` on top of the run's mean wind and turbulence (the
loop's wind block, :class:`tsdesign.sim.blocks.Wind`);
the start trim and its crab use W(h0); the guidance holds the trim's
airspeed rather than its ground speed, and its crab follows
sin ψ(h) = sin ψ(h0) · W(h)/W(h0) (:class:`~.guidance.GlidePath`); the law's
air-relative premises and the touchdown sideslip read the wind at the
aircraft's height.

The benchmark's own mean wind ([CALC] §3; ``wind_profile = "calc"``,
:class:`CalcBuildUp`) is not a profile in height but a build-up along the
descent: trimmed in W_X0 = 1.6 W_X33 along the runway and no crosswind, with

    s = min(1, ((H − H0) / (H0 − 15 m))²),                              (2)

H the main gear's height (here the c.g. height above its touchdown height, which
differs from it by the attitude's change of the gear's lever arm, centimetres),
H0 its start value, the along-runway wind is W_X0 + (W_X33 − W_X0) s and the
crosswind W_Y33 s: both reach their 33-ft values at 15 m and stay there.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["WIND_PROFILES", "REFERENCE_HEIGHT_M", "ROUGHNESS_M", "PROFILE_HEIGHTS_M", "CALC_START_FACTOR",
           "CALC_FULL_HEIGHT_M", "CalcBuildUp", "build_up_fraction", "log_profile_factor", "WindShear"]

# LandingSettings.wind_profile: "constant", the mean wind the same at every height; "log", eq. (1); "calc", eq. (2)
WIND_PROFILES = ("constant", "log", "calc")
CALC_START_FACTOR = 1.6   # [CALC] §3: the along-runway wind at the start is 1.6 times its 33-ft value
CALC_FULL_HEIGHT_M = 15.0  # [CALC] §3: the winds reach their 33-ft values at 15 m of gear height

_FT = 0.3048
REFERENCE_HEIGHT_M = 33.0 * _FT      # CALC Table 5: the mean wind is given at 33 ft
ROUGHNESS_M = 0.15 * _FT             # MIL-F-8785C §3.7.3.3, Category C flight phases
PROFILE_HEIGHTS_M = (3.0 * _FT, 1000.0 * _FT)  # where eq. (1) applies; held at its end values outside


def log_profile_factor(height_m):
    """W(h)/W_ref of eq. (1) at the height(s) ``height_m`` [m] above the ground (floats or
    arrays; the height clipped to :data:`PROFILE_HEIGHTS_M`; 1 at :data:`REFERENCE_HEIGHT_M`)."""
    h = np.clip(height_m, *PROFILE_HEIGHTS_M)
    return np.log(h / ROUGHNESS_M) / math.log(REFERENCE_HEIGHT_M / ROUGHNESS_M)


class WindShear:
    """The mean wind's change with height, W_ref · (W(h)/W_ref − 1), of R runs, as an increment to
    the wind a flight model is given (its mean wind W_ref plus turbulence).

    Parameters
    ----------
    mean_wind_m_s : (k,) (one run, or every run's) or (R, k)
        Each run's mean wind at :data:`REFERENCE_HEIGHT_M`, in the plant's wind components
        ((north, east, down) for the 6-DOF plant, (north, down) for the plane of symmetry), m/s.
    h_index, x_index : int
        Where the c.g. height h [m] and the along-track position x [m] sit in the plant's state.
    runway_slope : float or (R,)
        The runway's slope s: the height above the ground is h − s·x.
    """

    def __init__(self, mean_wind_m_s, h_index: int, x_index: int, runway_slope=0.0):
        self.mean = np.atleast_2d(np.asarray(mean_wind_m_s, dtype=float))
        self.slope = np.atleast_1d(np.asarray(runway_slope, dtype=float))
        self.h_index, self.x_index = h_index, x_index

    @classmethod
    def of(cls, shears: list[WindShear]) -> WindShear:
        """The runs' shears stacked, one row per run (a batch)."""
        return cls(np.concatenate([s.mean for s in shears]), shears[0].h_index, shears[0].x_index,
                   np.concatenate([s.slope for s in shears]))

    def take(self, idx: np.ndarray) -> WindShear:
        """Runs ``idx`` of a stacked shear (a batch's rows)."""
        return WindShear(self.mean[idx], self.h_index, self.x_index, self.slope[idx])

    def height_m(self, x: np.ndarray) -> np.ndarray:
        """The c.g. height above the ground, h − s·x, of the runs' states x (R, n)."""
        x = np.asarray(x, dtype=float)
        return x[..., self.h_index] - self.slope * x[..., self.x_index]

    def factor(self, x: np.ndarray) -> np.ndarray:
        """W(h)/W_ref at state(s) x."""
        return log_profile_factor(self.height_m(x))

    def increment(self, x: np.ndarray) -> np.ndarray:
        """W(h) − W_ref [m/s] at the runs' states x (R, n): shape (R, k)."""
        return self.mean * (self.factor(x) - 1.0)[..., None]



def build_up_fraction(height_m, start_m):
    """s of eq. (2) at gear height(s) ``height_m`` for the start height ``start_m`` (floats or arrays)."""
    h0 = np.asarray(start_m, dtype=float)
    return np.minimum(1.0, ((np.asarray(height_m, dtype=float) - h0) / (h0 - CALC_FULL_HEIGHT_M)) ** 2)


class CalcBuildUp:
    """The benchmark's mean-wind build-up (eq. (2)) of R runs as an increment to the run's 33-ft
    mean wind W33 (NED, or (north, down) for the plane of symmetry): along the runway
    W_N33 (1.6 − 0.6 s − 1), across W_E33 (s − 1), vertical 0.

    Parameters
    ----------
    mean_wind_m_s : (k,) or (R, k): W33 in the plant's components
    h_index, x_index : the c.g. height and along-track position in the plant's state
    runway_slope : s_r: the height above the ground is h − s_r·x
    touchdown_cg_height_m : the c.g. height with the gear on the runway (H = h − s_r x − this)
    start_m : H0, the start's gear height
    """

    def __init__(self, mean_wind_m_s, h_index: int, x_index: int, runway_slope=0.0, touchdown_cg_height_m=0.0,
                 start_m=300.0):
        self.mean = np.atleast_2d(np.asarray(mean_wind_m_s, dtype=float))
        self.slope, self.h_td, self.start = (np.atleast_1d(np.asarray(v, dtype=float))
                                             for v in (runway_slope, touchdown_cg_height_m, start_m))
        self.h_index, self.x_index = h_index, x_index

    @classmethod
    def of(cls, parts: list[CalcBuildUp]) -> CalcBuildUp:
        """The runs' build-ups stacked, one row per run (a batch)."""
        return cls(np.concatenate([p.mean for p in parts]), parts[0].h_index, parts[0].x_index,
                   *(np.concatenate([getattr(p, k) for p in parts]) for k in ("slope", "h_td", "start")))

    def take(self, idx: np.ndarray) -> CalcBuildUp:
        return CalcBuildUp(self.mean[idx], self.h_index, self.x_index,
                           *(v[idx] if v.size > 1 else v for v in (self.slope, self.h_td, self.start)))

    def fraction(self, x: np.ndarray) -> np.ndarray:
        """s of eq. (2) at the runs' states x (R, n)."""
        x = np.asarray(x, dtype=float)
        return build_up_fraction(x[..., self.h_index] - self.slope * x[..., self.x_index] - self.h_td, self.start)

    def increment(self, x: np.ndarray) -> np.ndarray:
        """W(H) − W33 [m/s] at the runs' states x (R, n): shape (R, k)."""
        s = self.fraction(x)
        inc = np.zeros(np.broadcast_shapes(s.shape + (1,), self.mean.shape))
        inc[..., 0] = self.mean[..., 0] * (CALC_START_FACTOR - 1.0) * (1.0 - s)
        if self.mean.shape[-1] == 3:
            inc[..., 1] = self.mean[..., 1] * (s - 1.0)
        return inc
