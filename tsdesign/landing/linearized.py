"""The landing loop linearised where it flies, and the engineering verdict of a law that has no
design model: the benchmark's baseline (:mod:`.calc_baseline`).

A TS/LMI law's verdict is taken on its design model's frozen loops
(:func:`tsdesign.lmi.engineering.analyze_design`).  The baseline has no such model: its loop is
the nonlinear aircraft with its actuators and the law's own states.  Here that loop — the same
blocks a landing flies (:func:`~.flight.batch_loop`), position limits removed — is linearised by
central differences at points of the approach on the glide path (still air, no ILS noise, above
the flare), states z = (plant states less the along-runway distance x, actuator positions,
the law's states):

    ż = A_cl z,  A_cl = A_ol + B C_u,

with B = ∂ż/∂u_c (the actuators' lags) and C_u = ∂u_c/∂z (the law, through the signals it reads:
the plant's derivative included, its accelerometers).  The loop broken at the actuators is
L_u(s) = −C_u (sI − A_ol)⁻¹ B (docs/margins.md), whose margins
:func:`~tsdesign.lmi.engineering.analyze_loops` gives as for a TS law's frozen loops.  x is
dropped: the distance along the beam is not regulated (a zero eigenvalue of translation along
the path), it only moves the point; the reference model and the output-error integrals of the
loop are dropped too (the baseline does not read them).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import InvalidInput
from ..lmi.engineering import analyze_loops
from .benchmark import KT_M_S, nominal

__all__ = ["LINEARIZATION_POINTS", "linearized_loop", "loop_verdict"]

# the points of the approach the verdict linearises at: (name, the run's parameters, gear height on the glide path)
LINEARIZATION_POINTS = (
    ("150 t, 21 % MAC, 300 m", nominal(), 300.0),
    ("150 t, 21 % MAC, 100 m", nominal(), 100.0),
    ("150 t, 21 % MAC, 30 m", nominal(), 30.0),
    ("120 t, 15 % MAC, 300 m", nominal(mass_kg=120e3, xcg_percent_mac=15.0), 300.0),
    ("180 t, 41 % MAC, 300 m", nominal(mass_kg=180e3, xcg_percent_mac=41.0), 300.0),
    ("150 t, 15 kt crosswind, 100 m", nominal(crosswind_m_s=15.0 * KT_M_S), 100.0),
)
_STEP = 1e-6  # the central differences' relative step


def _still(settings):
    """The approach without what moves in time (turbulence, ILS noise, wind steps): the frozen loop."""
    return dataclasses.replace(settings, turbulence="none", ils_noise_ua=None, ils_model="agard", wind_steps=(),
                               protocol="tsdesign" if settings.protocol == "calc" else settings.protocol)


def linearized_loop(bundle, params: dict[str, Any], gear_height_m: float) -> dict[str, Any]:
    """The loop of the run ``params`` at gear height ``gear_height_m`` on its glide path,
    linearised (module docstring): ``A_cl``, ``A_ol``, ``B``, ``C_u``, the kept states' ``names``,
    ``z0`` and ``input_names``."""
    from .flight import batch_loop, set_up_run

    if not _is_dynamic(bundle):
        raise InvalidInput("linearized_loop: the law must have states of its own (the benchmark's baseline); "
                           "a TS/LMI law's verdict is its design model's (lmi.engineering.analyze_design)")
    bundle = dataclasses.replace(bundle, settings=_still(bundle.settings))
    ap = set_up_run(bundle, params)
    loop = batch_loop(bundle, [ap])
    names = tuple(ap.plant.state_names)
    ih, ix = names.index("h"), names.index("x")
    z0 = loop.z0[0].copy()
    above = float(ap.plant.ground_clearance_m(ap.trim.x[None])[0])
    if not (bundle.settings.flare_height_m < gear_height_m <= above + 1e-6):
        raise InvalidInput(f"gear_height_m must be above the flare ({bundle.settings.flare_height_m:g} m) and at "
                           f"most the start's {above:.4g} m, got {gear_height_m!r}")
    # along the glide path: down by the height to lose, forward by it over tan(-gamma)
    drop = above - gear_height_m
    z0[ih] -= drop
    z0[ix] += drop / math.tan(-math.radians(params["glide_slope_deg"]))
    n, m, nm, ny, nc = loop.n, loop.m, loop.nm, loop.ny, loop.nc
    keep = np.array([i for i in range(n) if i != ix] + list(range(n, n + m))
                    + list(range(n + m + nm + ny, n + m + nm + ny + nc)))
    k = keep.size
    h = _STEP * np.maximum(1.0, np.abs(z0[keep]))
    Z = np.tile(z0, (2 * k + 1, 1))
    Z[np.arange(k), keep] += h
    Z[k + np.arange(k), keep] -= h
    tiled = loop.take(np.zeros(2 * k + 1, dtype=int))
    ev = tiled.evaluate(np.zeros(2 * k + 1), Z, free=True)
    if not (np.all(np.isfinite(ev.zdot)) and np.all(np.isfinite(ev.u_cmd))):
        raise InvalidInput("linearized_loop: the loop could not be evaluated around the point")
    A_cl = ((ev.zdot[:k] - ev.zdot[k:2 * k]) / (2 * h)[:, None]).T[keep]
    C_u = ((ev.u_cmd[:k] - ev.u_cmd[k:2 * k]) / (2 * h)[:, None]).T
    # B: the actuators' response to the command, ∂(rates)/∂(command) at the point's positions
    d0, u0 = z0[n:n + m], ev.u_cmd[2 * k]
    du = _STEP * np.maximum(1.0, np.abs(u0))
    B = np.zeros((k, m))
    rows = n - 1 + np.arange(m)  # the actuator positions' rows among the kept states
    for j in range(m):
        up, dn = u0.copy(), u0.copy()
        up[j] += du[j]
        dn[j] -= du[j]
        _, r_up = loop.act.output_and_rates(d0[None], up[None])
        _, r_dn = loop.act.output_and_rates(d0[None], dn[None])
        B[rows, j] = (r_up[0] - r_dn[0]) / (2 * du[j])
    A_ol = A_cl - B @ C_u
    kept = [names[i] for i in range(n) if i != ix] + [f"{u}_position" for u in ap.plant.input_names] + list(
        getattr(loop.law, "controller_state_names", ()) or [f"law_{i}" for i in range(nc)])
    return {"A_cl": A_cl, "A_ol": A_ol, "B": B, "C_u": C_u, "names": tuple(kept), "z0": z0[keep],
            "input_names": tuple(ap.plant.input_names)}


def _is_dynamic(bundle) -> bool:
    from .calc_baseline import CalcBaseline

    return isinstance(bundle.design, CalcBaseline)


def loop_verdict(bundle, points=LINEARIZATION_POINTS) -> dict[str, Any]:
    """results.json's ``engineering`` of a law with states of its own: the margins at the actuators
    of its loop linearised at ``points`` ((name, parameters, gear height) each; module docstring)."""
    loops = {}
    for name, params, height in points:
        lin = linearized_loop(bundle, params, height)
        loops[name] = (lin["A_cl"], {"actuator": ((lin["A_ol"], lin["B"], -lin["C_u"],
                                                   np.zeros((lin["B"].shape[1],) * 2)), lin["input_names"])})
    out = analyze_loops(loops, method="the nonlinear landing loop (aircraft, actuators, the law's states) linearised "
                                      "by central differences on the glide path in still air; broken at the "
                                      "actuators: loop at a time (1/S_jj - 1), all loops (disk margin, mu upper "
                                      "bound with diagonal scaling; the same delay in every channel)")
    out["scope"] = (f"The nonlinear landing loop (aircraft, actuators with their lags, the law's own states) "
                    f"linearised at {len(loops)} points on the glide path ({'; '.join(loops)}), in still air "
                    "without ILS noise, above the flare.")
    out["sensor_breaks"] = ("not computed: the law reads derived signals (load factors, vertical speed, track, "
                            "calibrated airspeed, ILS deviations), not the plant's states one for one")
    return out
