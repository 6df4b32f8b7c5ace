"""The main landing gear's kinematics and the benchmark's six touchdown outputs
(docs/a310_benchmark.md §4; [CALC] §1: HTP60, XTP, VZTP, YTP, PHI, SSTP).

The gear sits at r_g = (x_L, 0, z_L) in body axes (the A310's ``gear_x_m``,
``gear_z_m``).  With the runway frame of :mod:`.guidance` (x along the runway
from the threshold, y to the right, z = −h down) and R = R_{b->v}(φ, θ, ψ):

* position  p_g = (x, y, −h) + R r_g;                               (G1)
* velocity  ṗ_g = R (v_b + ω × r_g),  ω × r_g = (q z_L, r x_L − p z_L, −q x_L),  (G2)
  with v_b = (u, v, w) the body velocity over the ground (the flight model's);
* gear height above a runway of slope s: H_LG = −z_g − s x_g (the plant's
  ``ground_clearance_m``), its sink rate relative to the runway
  VZ = −Ḣ_LG = ż_g + s ẋ_g (positive down);                            (G3)
* gear sideslip: the angle of the gear's ground track to the body axis,
  SSTP = atan2(ẏ_g, ẋ_g) − ψ (wrapped to ±π).                           (G4)

HTP60 is H_LG where the gear passes x_g = 60 m, interpolated linearly between
the output samples.  A gear that meets the runway before 60 m has no height
there; HTP60 is then the height its touchdown path would have at 60 m,
−(60 − x_g,TD) · VZ/ẋ_g (negative: a short landing, and continuous in the
touchdown point, so that the benchmark's Gaussian fit reads it).
The plane-of-symmetry plant has v = p = r = φ = ψ = 0 and y = 0.
"""

from __future__ import annotations

import math

import numpy as np

from ..aircraft.rotations import euler_to_dcm

__all__ = ["BENCHMARK_OUTPUTS", "HTP60_X_M", "benchmark_outputs", "gear_kinematics", "htp60_m"]

HTP60_X_M = 60.0  # [CALC] §1: HTP60 is the gear's height 60 m past the threshold

# the benchmark's outputs as runs.csv's columns, in its units
BENCHMARK_OUTPUTS = ("htp60_m", "xtp_m", "vztp_ft_s", "ytp_m", "phi_deg", "sstp_deg")

_ANGLES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi")


def _get(x: np.ndarray, names: tuple[str, ...], name: str) -> np.ndarray:
    return x[..., names.index(name)] if name in names else np.zeros(x.shape[:-1])


def gear_kinematics(plant, x: np.ndarray) -> dict[str, np.ndarray]:
    """The gear's runway-frame position and velocity at state(s) ``x`` (..., n) of a landing
    plant (by state name): ``x_m``, ``y_m``, ``height_m`` (H_LG), ``vx_m_s``, ``vy_m_s``,
    ``sink_m_s`` (eq. G3, relative to the runway) and ``sideslip_rad`` (eq. G4)."""
    names = tuple(plant.state_names)
    x = np.asarray(x, dtype=float)
    P = plant.full.params
    gx, gz, s = float(P.gear_x_m), float(P.gear_z_m), float(P.runway_slope)
    u, v, w, p, q, r, phi, theta, psi = (_get(x, names, k) for k in _ANGLES)
    R = euler_to_dcm(phi, theta, psi)
    # (G1)
    xg = _get(x, names, "x") + R[0] * gx + R[2] * gz
    yg = _get(x, names, "y") + R[3] * gx + R[5] * gz
    zg = -_get(x, names, "h") + R[6] * gx + R[8] * gz
    # (G2): the body velocity of the gear, then to the runway frame
    bx, by, bz = u + q * gz, v + r * gx - p * gz, w - q * gx
    vx = R[0] * bx + R[1] * by + R[2] * bz
    vy = R[3] * bx + R[4] * by + R[5] * bz
    vz = R[6] * bx + R[7] * by + R[8] * bz
    track = np.arctan2(vy, vx) - psi
    return {"x_m": xg, "y_m": yg, "height_m": -zg - s * xg, "vx_m_s": vx, "vy_m_s": vy, "sink_m_s": vz + s * vx,
            "sideslip_rad": (track + np.pi) % (2.0 * np.pi) - np.pi}


def htp60_m(plant, X: np.ndarray, touchdown: dict[str, float] | None = None) -> float:
    """HTP60 (module docstring) of a trajectory ``X`` (T, n) ending on the runway, ``touchdown``
    the gear's kinematics at touchdown (:func:`gear_kinematics` of the touchdown state; used
    when the gear meets the runway before 60 m).  NaN when the trajectory starts past 60 m."""
    g = gear_kinematics(plant, X)
    xs, hs = g["x_m"], g["height_m"]
    past = np.flatnonzero(xs >= HTP60_X_M)
    if past.size and past[0] > 0 and (touchdown is None or touchdown["x_m"] >= HTP60_X_M):
        k = int(past[0])
        a = (HTP60_X_M - xs[k - 1]) / (xs[k] - xs[k - 1])
        return float(hs[k - 1] + a * (hs[k] - hs[k - 1]))
    if past.size and past[0] == 0:
        return math.nan
    if touchdown is None or not touchdown["vx_m_s"] > 0:
        return math.nan
    return float(-(HTP60_X_M - touchdown["x_m"]) * touchdown["sink_m_s"] / touchdown["vx_m_s"])


def benchmark_outputs(plant, X: np.ndarray, x_touchdown: np.ndarray) -> dict[str, float]:
    """The benchmark's six outputs in its units ([CALC] §1, runs.csv's columns): ``htp60_m``,
    ``xtp_m``, ``vztp_ft_s`` (the gear's sink rate relative to the runway), ``ytp_m``,
    ``phi_deg`` and ``sstp_deg`` (the gear's sideslip; NaN, like ``ytp_m``, without a lateral
    axis); ``X`` the trajectory, ``x_touchdown`` the state at zero gear height."""
    if not hasattr(getattr(getattr(plant, "full", None), "params", None), "gear_x_m"):
        return dict.fromkeys(BENCHMARK_OUTPUTS, math.nan)  # a plant without a main gear's position
    td = {k: float(v) for k, v in gear_kinematics(plant, x_touchdown).items()}
    lateral = "y" in plant.state_names
    phi = _get(np.asarray(x_touchdown, float), tuple(plant.state_names), "phi")
    return {"htp60_m": htp60_m(plant, X, td), "xtp_m": td["x_m"], "vztp_ft_s": td["sink_m_s"] / 0.3048,
            "ytp_m": td["y_m"] if lateral else math.nan,
            "phi_deg": math.degrees(float(phi)) if lateral else math.nan,
            "sstp_deg": math.degrees(td["sideslip_rad"]) if lateral else math.nan}
