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
loop are dropped too (the baseline does not read them).  Broken at the measured signals
(:func:`sensor_loop`: the law reads s(z) + v), ż = A_s z + B_s v, s = C_s z and
L_y(s) = −C_s (sI − A_s)⁻¹ B_s; ∂u_c/∂s gives the noise-to-command table.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import InvalidInput
from ..lmi.engineering import analyze_loops
from .benchmark import KT_M_S, nominal

__all__ = ["LINEARIZATION_POINTS", "SIGNAL_ERRORS", "linearized_loop", "loop_verdict", "noise_rows", "sensor_loop"]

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


def _point(bundle, params: dict[str, Any], gear_height_m: float):
    """(the loop of the run ``params`` in still air, its full state at gear height ``gear_height_m``
    on the glide path, the kept states' indices, the run): the point both breaks linearise at."""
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
    return loop, z0, keep, ap


def linearized_loop(bundle, params: dict[str, Any], gear_height_m: float) -> dict[str, Any]:
    """The loop of the run ``params`` at gear height ``gear_height_m`` on its glide path,
    linearised (module docstring): ``A_cl``, ``A_ol``, ``B``, ``C_u``, the kept states' ``names``,
    ``z0`` and ``input_names``."""
    return _actuator_break(*_point(bundle, params, gear_height_m))


def _actuator_break(loop, z0: np.ndarray, keep: np.ndarray, ap) -> dict[str, Any]:
    """:func:`linearized_loop` at the point :func:`_point` gives."""
    names = tuple(ap.plant.state_names)
    ix = names.index("x")
    n, m, nc = loop.n, loop.m, loop.nc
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


def sensor_loop(bundle, params: dict[str, Any], gear_height_m: float) -> dict[str, Any]:
    """The baseline's loop of :func:`linearized_loop` broken at its measured signals
    (:data:`~.calc_baseline.SIGNALS`): with the law reading s = s(z) + v,
    ż = f(z, s(z) + v), linearised as ż = A_s z + B_s v and s = C_s z, so that
    L_y(s) = −C_s (sI − A_s)⁻¹ B_s and the closed loop A_s + B_s C_s is A_cl; ``D_u`` = ∂u_c/∂s,
    the commands' proportional answer to a signal (the noise-to-command table); ``signal_names``."""
    from .calc_baseline import SIGNALS

    loop, z_full, keep, ap = _point(bundle, params, gear_height_m)
    lin = _actuator_break(loop, z_full, keep, ap)
    n, m, nm, ny, nc = loop.n, loop.m, loop.nm, loop.ny, loop.nc
    ix = tuple(loop.plant.state_names).index("x")
    kept_plant = [i for i in range(n) if i != ix]

    def parts(z: np.ndarray, v: np.ndarray | None):
        """(the kept states' rates, the signals, the commands) at full states z (K, nz), the law reading s + v."""
        x, d, xc = z[:, :n], z[:, n:n + m], z[:, n + m + nm + ny:]
        tt = np.zeros(z.shape[0])
        tiled = loop.take(np.zeros(z.shape[0], dtype=int))
        w = None if tiled.wind is None else tiled.wind.at(tt, x)
        dx, _ = tiled.plant.evaluate(tt, x, d, w)
        sig = tiled.law.signals(tt, x, dx, w)
        read = sig if v is None else {k: sig[k] + v[:, j] for j, k in enumerate(SIGNALS)}
        u_cmd, dxc = tiled.law.control(read, xc)
        _, dd = tiled.act.output_and_rates(d, u_cmd)
        rates = np.concatenate([dx, dd, dxc], axis=1)[:, [*kept_plant, *range(n, n + m + nc)]]
        return rates, np.stack([sig[k] for k in SIGNALS], axis=1), u_cmd

    k = keep.size
    h = _STEP * np.maximum(1.0, np.abs(z_full[keep]))
    Z = np.tile(z_full, (2 * k, 1))
    Z[np.arange(k), keep] += h
    Z[k + np.arange(k), keep] -= h
    s0 = parts(z_full[None], None)[1]
    _, sig_z, _ = parts(Z, None)
    # A_s: the law reads the signals of the point (v = s0 - s(z)): its answer does not move with z
    rates_held, _, _ = parts(Z, s0 - sig_z)
    A_s = ((rates_held[:k] - rates_held[k:]) / (2 * h)[:, None]).T
    C_s = ((sig_z[:k] - sig_z[k:]) / (2 * h)[:, None]).T
    ns = len(SIGNALS)
    hv = _STEP * np.maximum(1.0, np.abs(s0[0]))
    Vp = np.zeros((2 * ns, ns))
    Vp[np.arange(ns), np.arange(ns)] = hv
    Vp[ns + np.arange(ns), np.arange(ns)] = -hv
    rates_v, _, u_v = parts(np.tile(z_full, (2 * ns, 1)), Vp)
    B_s = ((rates_v[:ns] - rates_v[ns:]) / (2 * hv)[:, None]).T
    D_u = ((u_v[:ns] - u_v[ns:]) / (2 * hv)[:, None]).T
    return {**lin, "A_s": A_s, "B_s": B_s, "C_s": C_s, "D_u": D_u, "signal_names": SIGNALS}


# typical errors (1 sigma, SI) of the baseline's measured signals, with their basis (the noise-to-command table)
SIGNAL_ERRORS: dict[str, tuple[float, str]] = {
    "p": (math.radians(0.05), "IRS body rate, 0.05 deg/s"), "q": (math.radians(0.05), "IRS body rate, 0.05 deg/s"),
    "r": (math.radians(0.05), "IRS body rate, 0.05 deg/s"), "phi": (math.radians(0.05), "IRS attitude, 0.05 deg"),
    "psi": (math.radians(0.05), "IRS heading, 0.05 deg"), "n_y": (0.005, "IRS accelerometer, 0.005 g"),
    "n_z": (0.005, "IRS accelerometer, 0.005 g"), "v_z": (0.3, "IRS/baro inertial vertical speed, 0.3 m/s"),
    "v_g": (0.5, "IRS ground speed, 0.5 m/s"), "chi": (math.radians(0.1), "IRS track angle, 0.1 deg"),
    "dv_c": (0.5, "air data calibrated airspeed, 0.5 m/s"), "h_lg": (0.3, "radio altimeter, 0.3 m"),
    "dY": (1.75, "localizer noise 2.5 uA at the threshold (CALC: 1 uA = 0.7 m), 1.75 m"),
    "dZ": (0.84, "glide deviation noise 10 uA at 3 km (CALC: 625 uA = 1 deg), 0.84 m"),
}


def _is_dynamic(bundle) -> bool:
    from .calc_baseline import CalcBaseline

    return isinstance(bundle.design, CalcBaseline)


def loop_verdict(bundle, points=LINEARIZATION_POINTS) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """results.json's ``engineering`` and ``noise_to_command`` of the benchmark's baseline: the
    margins at the actuators and at the measured signals of its loop linearised at ``points``
    ((name, parameters, gear height) each; module docstring, :func:`sensor_loop`)."""
    loops, D = {}, {}
    for name, params, height in points:
        lin = sensor_loop(bundle, params, height)
        m, ns = lin["B"].shape[1], len(lin["signal_names"])
        loops[name] = (lin["A_cl"], {"actuator": ((lin["A_ol"], lin["B"], -lin["C_u"], np.zeros((m, m))),
                                                  lin["input_names"]),
                                     "sensor": ((lin["A_s"], lin["B_s"], -lin["C_s"], np.zeros((ns, ns))),
                                                lin["signal_names"])})
        D[name] = (lin["D_u"], lin["input_names"], lin["signal_names"])
    out = analyze_loops(loops, method="the nonlinear landing loop (aircraft, actuators, the law's states) linearised "
                                      "by central differences on the glide path in still air; broken at the "
                                      "actuators: loop at a time (1/S_jj - 1), all loops (disk margin, mu upper "
                                      "bound with diagonal scaling; the same delay in every channel)")
    out["scope"] = (f"The nonlinear landing loop (aircraft, actuators with their lags, the law's own states) "
                    f"linearised at {len(loops)} points on the glide path ({'; '.join(loops)}), in still air "
                    "without ILS noise, above the flare; broken at the actuators and at the measured signals.")
    out["sensor_breaks"] = ("the law's measured signals (body rates, bank, heading, load factors, vertical and "
                            "ground speeds, track, calibrated airspeed, radio altimeter, ILS deviations), each broken "
                            "where the law reads it")
    return out, noise_rows(D)


def noise_rows(D: dict[str, tuple[np.ndarray, tuple[str, ...], tuple[str, ...]]]) -> list[dict[str, Any]]:
    """The noise-to-command table of the baseline: |∂u_c/∂s| σ per signal and command, the largest
    over the points (:data:`SIGNAL_ERRORS`; the integrators' slower answer to a bias is not in it)."""
    rows = []
    first = next(iter(D.values()))
    inputs, signals = first[1], first[2]
    for k, sname in enumerate(signals):
        if sname not in SIGNAL_ERRORS:
            continue
        sigma, basis = SIGNAL_ERRORS[sname]
        for j, u in enumerate(inputs):
            vals = {p: abs(d[0][j, k]) * sigma for p, d in D.items()}
            p = max(vals, key=vals.get)
            rows.append({"sensor": sname, "error_SI": sigma, "basis": basis, "input": u, "command_SI": vals[p],
                         "point": p})
    return rows
