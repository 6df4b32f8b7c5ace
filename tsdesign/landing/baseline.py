"""The autoland's classical gain-scheduled baseline (recipe ``[landing.baseline]``).

Classical gain scheduling as a flight-control engineer would start it: the
aircraft linearised at a few operating points along the approach (the
recipe's approach airspeed on the glide slope, at the c.g. heights
``heights_m``), one LTI H∞ design per point with the recipe's reference
model, weights, actuator lags and pole region, and the gains interpolated
linearly in the height h between the points (held outside them).  Written
as a law on a grid TS model — hat-function weights over h — it flies with
the same runtime, guidance and offsets as the TS/LMI law; only the gains
differ.  The same points designed together with one Lyapunov matrix would
be a TS design (quadratic PDC on the grid); the baseline is the
independent one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..polytope import GridWeights, TSModel, with_actuator_lags

__all__ = ["BASELINE_KINDS", "BaselineSettings", "height_grid_model"]

# [landing.baseline] kind: "gain-schedule", the LTI H-inf designs interpolated in h (this module); "calc", the
# benchmark's own classical autoland (calc_baseline.py)
BASELINE_KINDS = ("gain-schedule", "calc")


@dataclass(frozen=True)
class BaselineSettings:
    """``[landing.baseline]`` (SI): the operating points and how many of the campaign's runs it flies."""

    airspeed_m_s: float = 66.0
    heights_m: tuple[float, ...] = (6.0, 30.0, 100.0, 350.0)
    runs: int | None = None  # the first `runs` runs of the campaign (None: all of them)
    kind: str = "gain-schedule"  # BASELINE_KINDS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.airspeed_m_s) and self.airspeed_m_s > 0):
            raise InvalidInput(f"landing.baseline.airspeed_m_s must be a number > 0, got {self.airspeed_m_s!r}")
        h = np.asarray(self.heights_m, dtype=float)
        if h.ndim != 1 or h.size < 2 or not np.all(np.isfinite(h)) or np.any(h < 0) or np.any(np.diff(h) <= 0):
            raise InvalidInput(f"landing.baseline.heights_m must be at least two increasing heights >= 0 m, "
                               f"got {list(self.heights_m)}")
        if self.kind not in BASELINE_KINDS:
            raise InvalidInput(f"landing.baseline.kind must be one of {BASELINE_KINDS}, got {self.kind!r}")
        if self.runs is not None and not (isinstance(self.runs, int) and self.runs >= 1):
            raise InvalidInput(f"landing.baseline.runs must be an integer >= 1, got {self.runs!r}")


def height_grid_model(plant, settings: BaselineSettings, flight_path_angle_rad: float,
                      lags: dict[str, float] | None) -> TSModel:
    """The plant linearised at wings-level trims at ``settings.airspeed_m_s`` on the
    flight path at each c.g. height of ``settings.heights_m``, as a TS model whose
    weights are the hat functions over h (linear interpolation between the points),
    with the actuators' first-order lags ``lags`` appended (None: none)."""
    H = np.asarray(settings.heights_m, dtype=float)
    A, B = [], []
    for h in H:
        tr = plant.trim(airspeed_m_s=settings.airspeed_m_s, flight_path_angle_rad=flight_path_angle_rad,
                        altitude_m=float(h))
        a, b = plant.linearize(tr.x, tr.u)
        A.append(a)
        B.append(b)
    ts = TSModel(np.array(A), np.array(B), [GridWeights("h", H, np.eye(H.size))], tuple(plant.state_names),
                 tuple(plant.input_names), premise_states=("h",))
    return with_actuator_lags(ts, lags) if lags else ts
