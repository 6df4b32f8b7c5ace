"""Can the aircraft follow a reference at all?  A check before flying.

For a speed/altitude reference (V_r(t), h_r(t)) the quasi-steady demand at
each instant is the trim at (V_r, h_r) with the flight-path angle that also
pays for the commanded acceleration: along the flight path
m V̇ = T − D − m g sin γ, so an acceleration V̇ costs the thrust of a climb
with sin γ_eq = sin γ + V̇/g, sin γ = ḣ/V.  Where that trim needs an input
beyond its position limit (or does not exist), the reference is not
feasible there — e.g. decelerating in a descent below idle thrust — and a
saturated, degraded response is the aircraft's answer, not the
controller's fault.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..aircraft.trim import TrimmablePlant
from ..errors import OutOfValidityDomain, TrimError

__all__ = ["G0_M_S2", "reference_feasibility"]

G0_M_S2 = 9.80665


def reference_feasibility(plant: TrimmablePlant, reference: Callable[[float], np.ndarray], t_final: float,
                          limits: tuple[np.ndarray, np.ndarray], *, speed_index: int = 0, altitude_index: int = 1,
                          dt: float = 1.0) -> list[str]:
    """One warning per stretch of time where the quasi-steady trim of the
    reference needs an input beyond its limits (module docstring).

    ``reference(t)`` gives [V_r, h_r, ...] (SI, at ``speed_index``,
    ``altitude_index``); it is sampled every ``dt`` seconds with central
    differences for V̇_r and ḣ_r.  ``limits`` are the absolute input limits
    the closed loop flies with.  Returns [] when every sample is feasible.
    """
    names = plant.input_names
    lo, hi = (np.asarray(v, dtype=float) for v in limits)
    times = np.arange(0.0, t_final + 1e-9, dt)
    bad: list[tuple[float, str]] = []
    for t in times:
        a, b = max(t - 0.5 * dt, 0.0), min(t + 0.5 * dt, t_final)
        ra, rb, r = reference(a), reference(b), reference(t)
        V, h = float(r[speed_index]), float(r[altitude_index])
        vdot = (float(rb[speed_index]) - float(ra[speed_index])) / (b - a) if b > a else 0.0
        hdot = (float(rb[altitude_index]) - float(ra[altitude_index])) / (b - a) if b > a else 0.0
        s = hdot / V + vdot / G0_M_S2
        if abs(s) >= 1.0:
            bad.append((t, f"needs sin(gamma_eq) = {s:.2f}"))
            continue
        try:
            tr = plant.trim(airspeed_m_s=V, altitude_m=h, flight_path_angle_rad=math.asin(s))
        except (TrimError, OutOfValidityDomain) as exc:
            bad.append((t, f"no trim ({str(exc).split(';')[0]})"))
            continue
        over = [f"{n} {u:.3g} beyond [{l_:.3g}, {h_:.3g}]" for n, u, l_, h_ in zip(names, tr.u, lo, hi, strict=True)
                if u < l_ or u > h_]
        if over:
            bad.append((t, "; ".join(over)))
    # one warning per contiguous stretch
    out: list[str] = []
    k = 0
    while k < len(bad):
        j = k
        while j + 1 < len(bad) and bad[j + 1][0] - bad[j][0] <= dt * 1.5:
            j += 1
        out.append(f"t = {bad[k][0]:.0f}-{bad[j][0]:.0f} s: the quasi-steady trim of the reference {bad[k][1]}")
        k = j + 1
    return out
