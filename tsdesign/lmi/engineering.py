"""An engineering verdict on a design at its frozen points: margins at the actuators and at the
sensors (loop at a time and all loops), time-delay margins, the frozen poles, and what a
typical sensor error commands of each surface.

The frozen loop at weights β is the design model's augmented system ([C] eq. (1)) under
u = K(β) ξ ([C] eq. (6)), ξ = (x, x_m, e_i), with the actuators' first-order lags added where
the design model does not have them (the loop the aircraft flies, short of its limits).  Two
breaks ([docs/margins.md](../../docs/margins.md)):

- at the actuators: the commands u_c cut, L_u(s) = −K(β) (sI − A_ξ)⁻¹ B_u (m × m, through the lags);
- at the sensors: the measured states x_meas cut (the law's K₁ x_meas and its integrators
  ė_i = C x_meas − C_m x_m read them), L_y(s) from the injected x_meas to the plant's x (n × n).

The reference r does not enter a loop's margins (it is an exogenous input).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .margins import (
    all_loop_delay_margin,
    frequency_grid,
    frequency_response,
    loop_at_a_time,
    multiloop_disk_margin,
    siso_margins,
)

__all__ = ["FrozenLoop", "SENSOR_ERRORS", "analyze_design", "analyze_loops", "frozen_loop", "frozen_loops",
           "loop_figures",
           "noise_rms", "noise_to_command", "observer_frozen_loop", "reference_noise"]

# Typical sensor errors (1 sigma, SI) by state name, with where the figure comes from, for a plant
# whose model file declares no [sensors] (tsdesign/aircraft/sensors.py): the generic inertial and
# air-data sensors; positions (h, y) have no generic sensor and so no row.  The noise-to-command table
# multiplies them by the law's proportional gains.
SENSOR_ERRORS: dict[str, tuple[float, str]] = {
    "V": (0.5, "air data airspeed, 0.5 m/s"),
    "u": (0.5, "body velocity from air data and IRS, 0.5 m/s"),
    "v": (0.5, "body velocity from air data and IRS, 0.5 m/s"),
    "w": (0.5, "body velocity from air data and IRS, 0.5 m/s"),
    "alpha": (math.radians(0.25), "angle-of-attack vane, 0.25 deg"),
    "theta": (math.radians(0.05), "IRS attitude, 0.05 deg"),
    "phi": (math.radians(0.05), "IRS attitude, 0.05 deg"),
    "psi": (math.radians(0.05), "IRS heading, 0.05 deg"),
    "p": (math.radians(0.05), "IRS body rate, 0.05 deg/s"),
    "q": (math.radians(0.05), "IRS body rate, 0.05 deg/s"),
    "r": (math.radians(0.05), "IRS body rate, 0.05 deg/s"),
}


ZERO_LOOP = 1e-9  # a loop-at-a-time response below this everywhere is a channel the law does not read


@dataclass
class FrozenLoop:
    """The two breaks of one frozen loop, as state-space (A, B, C, D) of L (negative feedback),
    and the closed loop's A."""

    point: str
    actuators: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    sensors: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    closed_A: np.ndarray
    input_names: tuple[str, ...]
    sensor_names: tuple[str, ...]
    K: np.ndarray = field(repr=False, default=None)
    sample_time_s: float | None = None  # the loops are discrete-time (a sampled law) when set
    sensor_command: tuple[np.ndarray, np.ndarray] | None = field(repr=False, default=None)
    # (C_u, D_u): the law's command u_c = C_u q + D_u x_meas at the sensor break (its states q, the sensed states)


def _frozen_point(design, aug, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Ā(β), B̄_u(β), K(β)) of the frozen loop at ``beta``."""
    beta = np.asarray(beta, dtype=float)
    return np.tensordot(beta, aug.A, axes=1), np.tensordot(beta, aug.Bu, axes=1), design.gains(beta)[0]


def _lags(lags_s: np.ndarray | None, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, Q, T⁻¹) of the actuators' lags (m,) (0: none): the plant's input is P δ + Q u_c with the
    lag states δ̇ = T⁻¹(Pᵀu_c − δ) of the lagged channels."""
    tau = np.zeros(m) if lags_s is None else np.asarray(lags_s, dtype=float)
    if tau.shape != (m,) or np.any(tau < 0) or not np.all(np.isfinite(tau)):
        raise InvalidInput(f"lags_s must be {m} time constants >= 0, got {tau}")
    lag = np.flatnonzero(tau > 0)
    P = np.zeros((m, lag.size))
    P[lag, np.arange(lag.size)] = 1.0
    Ti = np.diag(1.0 / tau[lag]) if lag.size else np.zeros((0, 0))
    return P, np.diag((tau == 0).astype(float)), Ti


def observer_frozen_loop(design, aug, beta: np.ndarray, observer, lags_s: np.ndarray | None = None,
                         point: str = "") -> FrozenLoop:
    """The frozen loop of the observer-based law (docs/observer.md, §6): states (ξ, δ, x̂) with the
    actuators' lags δ (``lags_s`` as in :func:`frozen_loop`), the law u_c = K₁x̂ + K₂x_m + K₃e_i
    (with ``observer.law_reads = "measured"``: u_c = K₁(S x + (I − S) x̂) + K₂x_m + K₃e_i, S = C_yᵀC_y,
    the measured states read as measured), the observer x̂̇ = A x̂ + B u_c + L C_y (x − x̂) fed the
    law's own command (its model has no lags). At the actuators the commands are cut on their way
    to the actuators (the observer still sees what the law sent: the usual break of an
    observer-based loop); at the sensors the measured states are cut where the integrators, the
    observer and (reading them as measured) the law read them."""
    A, Bu, K = _frozen_point(design, aug, beta)
    n, na, m = aug.n, aug.n_a, aug.m
    P, Q, Ti = _lags(lags_s, m)
    mL = P.shape[1]
    Ap, Bp = A[:n, :n], Bu[:n]
    L = observer.gains(beta)
    Cy = observer.C
    p = Cy.shape[0]
    if np.linalg.norm(A[n:, :n] @ (np.eye(n) - Cy.T @ Cy)) > 0:
        raise InvalidInput("the integrators read a state the observer does not measure (a tracked output must be "
                           "measured)")
    o = na + mL  # the observer's rows
    nq = o + n
    S = Cy.T @ Cy if observer.law_reads == "measured" else np.zeros((n, n))  # the states read as measured
    Kx = K[:, :n] * S.diagonal()  # the law's gains on the measured x (S selects columns) and on x̂
    Kh = K[:, :n] - Kx
    Kq = np.hstack([Kx, K[:, n:], np.zeros((m, mL)), Kh])  # u_c on q = (ξ, δ, x̂)
    Aq = np.zeros((nq, nq))
    Aq[:na, :na] = A  # the plant without its command, the law's reference model and integrators
    Aq[:na, na:o] = Bu @ P
    Aq[na:o, na:o] = -Ti
    Aq[o:, :n] = L @ Cy
    Aq[o:, o:] = Ap - L @ Cy
    Aq[o:] += Bp @ Kq  # the observer is fed the law's own command
    Bq = np.vstack([Bu @ Q, Ti @ P.T, np.zeros((n, m))])
    act = (Aq, Bq, -Kq, np.zeros((m, m)))
    closed = Aq + Bq @ Kq
    # at the sensors the loop reads the injected measurement where it read C_y x: the command's part
    # K₁SCᵀ y (through the lags and the plant, and to the observer), the integrators, the observer's L
    Ky = Kx @ Cy.T  # (m, p): the law's command from the measured states as measured
    Bcmd = Bq.copy()
    Bcmd[o:] = Bp  # where the law's command goes: the actuators (and the plant) and the observer
    Kq_s = Kq.copy()
    Kq_s[:, :n] = 0.0  # the law's command from its other inputs
    As = closed - Bcmd @ np.hstack([Kx, np.zeros((m, nq - n))])
    As[n:na, :n] = 0.0  # the integrators no longer see the true x ...
    As[o:, :n] -= L @ Cy  # ... nor does the observer
    Bs = np.zeros((nq, p))
    Bs[n:na] = A[n:, :n] @ Cy.T
    Bs[o:] = L
    Bs += Bcmd @ Ky
    Cs = np.hstack([Cy, np.zeros((p, nq - n))])
    sens = (As, Bs, -Cs, np.zeros((p, p)))
    return FrozenLoop(point, act, sens, closed, tuple(aug.ts_model.input_names), tuple(observer.measured), K,
                      None, (Kq_s, Ky))


def frozen_loop(design, aug, beta: np.ndarray, lags_s: np.ndarray | None = None, point: str = "",
                sample_time_s: float | None = None) -> FrozenLoop:
    """The frozen loop at ``beta`` with actuator lags ``lags_s`` (m,) (0: none; None: the design
    model's own actuators, as when it was designed with its lags).  ``sample_time_s``: the law
    is sampled and held (ZOH) at that period, so both breaks are the sampled-data loops at the
    samples (docs/margins.md, "Sampled laws"): the plant, lags and the law's integrators and
    reference model are discretised exactly with the command (and, at the sensor break, the
    injected measurement) held over a sample; their A, B, C, D are then discrete-time."""
    A, Bu, K = _frozen_point(design, aug, beta)
    n, na, m = aug.n, aug.n_a, aug.m
    P, Q, Ti = _lags(lags_s, m)
    mL = P.shape[1]
    E = P.T  # the lagged channels of the command
    # states q = (ξ, δ); plant input u_p = P δ + Q u_c
    nq = na + mL
    Aq = np.zeros((nq, nq))
    Aq[:na, :na] = A
    Aq[:na, na:] = Bu @ P
    Aq[na:, na:] = -Ti
    Bq = np.vstack([Bu @ Q, Ti @ E])
    Kq = np.hstack([K, np.zeros((m, mL))])
    # at the sensors: the law reads x_meas in K₁ and in the integrators' rows of A_ξ
    K1 = K[:, :n]
    Kc = np.hstack([K, np.zeros((m, mL))])
    Kc[:, :n] = 0.0  # the law's part on (x_m, e_i) alone
    Bx = np.zeros((nq, n))  # how x_meas enters ξ's controller rows (x_m, e_i)
    Bx[n:na, :] = A[n:, :n]
    Ao = Aq.copy()
    Ao[n:na, :n] = 0.0  # the controller rows no longer see the true x
    Cs = np.zeros((n, nq))
    Cs[:, :n] = np.eye(n)
    if sample_time_s is not None:  # the sampled-data loops: (A, [B_u, B_x]) held over a sample
        Aq, (Bq,) = _zoh(Aq, [Bq], sample_time_s)
        Ao, (Bo, Bx) = _zoh(Ao, [np.vstack([Bu @ Q, Ti @ E]), Bx], sample_time_s)
    else:
        Bo = Bq
    act = (Aq, Bq, -Kq, np.zeros((m, m)))
    closed = Aq + Bq @ Kq
    sens = (Ao + Bo @ Kc, Bx + Bo @ K1, -Cs, np.zeros((n, n)))
    return FrozenLoop(point, act, sens, closed, tuple(aug.ts_model.input_names), tuple(aug.ts_model.state_names), K,
                      sample_time_s, (Kc, K1))


def _zoh(A: np.ndarray, Bs: list[np.ndarray], T: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """(e^{AT}, [∫₀ᵀ e^{As} ds B for B in Bs]): the exact discretisation with held inputs."""
    from scipy.linalg import expm

    n = A.shape[0]
    widths = [B.shape[1] for B in Bs]
    M = np.zeros((n + sum(widths), n + sum(widths)))
    M[:n, :n] = A
    M[:n, n:] = np.hstack(Bs) if Bs else np.zeros((n, 0))
    Ed = expm(M * float(T))
    out, c = [], n
    for k in widths:
        out.append(Ed[:n, c:c + k])
        c += k
    return Ed[:n, :n], out


def _break_rows(loop, w: np.ndarray, names: tuple[str, ...], kind: str, point: str,
                stable: bool, dt: float | None = None) -> list[dict[str, Any]]:
    """Loop at a time on each channel and all channels at once, one record each (``dt``: a
    sampled loop's period)."""
    rows = []
    L = frequency_response(*loop, w, dt=dt)
    if not stable:
        zero = {"gain_margin_db": 0.0, "phase_margin_deg": 0.0, "disk_margin_db": 0.0, "disk_margin_deg": 0.0,
                "delay_margin_s": 0.0, "crossover_rad_s": None}
        for name in (*names, f"all {kind}s"):
            rows.append({"break": f"{kind}:{name}" if name in names else name, "point": point, **zero,
                         "note": "the frozen closed loop is not stable"})
        return rows
    lat = loop_at_a_time(L)
    for j, name in enumerate(names):
        def channel(x, j=j):
            return loop_at_a_time(frequency_response(*loop, x, dt=dt))[:, j]

        if not np.max(np.abs(lat[:, j])) > ZERO_LOOP:  # the law does not read this channel here
            rows.append({"break": f"{kind}:{name}", "point": point, "gain_margin_db": math.inf,
                         "phase_margin_deg": math.inf, "disk_margin_db": math.inf, "disk_margin_deg": 90.0,
                         "delay_margin_s": math.inf, "crossover_rad_s": None,
                         "note": "a zero loop at this point (the law does not read this channel here)"})
            continue
        rows.append({"break": f"{kind}:{name}", "point": point, **siso_margins(lat[:, j], w, channel).as_dict()})
    alpha, dgm, dpm = multiloop_disk_margin(L)
    tau, wc = all_loop_delay_margin(L, w)
    worst_gm = min(r["gain_margin_db"] for r in rows)
    worst_pm = min(abs(r["phase_margin_deg"]) for r in rows)
    rows.append({"break": f"all {kind}s", "point": point, "gain_margin_db": min(worst_gm, dgm),
                 "phase_margin_deg": min(worst_pm, dpm), "disk_margin_db": dgm, "disk_margin_deg": dpm,
                 "delay_margin_s": tau, "crossover_rad_s": wc,
                 "note": "gain and phase: the simultaneous disk margin's (every channel at once), or the "
                         "loop-at-a-time figure when smaller; delay: the same delay in every channel"})
    return rows


def frozen_loops(design, aug, points: dict[str, np.ndarray], lags_s: np.ndarray | None = None,
                 observer=None) -> list[FrozenLoop]:
    """The frozen loop at every point (name -> β) the verdict reads: the observer-based law's with an
    ``observer``, else the state-feedback law's, sampled when the design is."""
    sampled = (getattr(design, "constraints", None) or {}).get("sampled")
    T = None if sampled is None else float(sampled["sample_time_s"])
    if observer is not None and T is not None:
        raise InvalidInput("the verdict of an observer-based sampled law is not written")
    if observer is not None:
        return [observer_frozen_loop(design, aug, beta, observer, lags_s, name) for name, beta in points.items()]
    return [frozen_loop(design, aug, beta, lags_s, name, sample_time_s=T) for name, beta in points.items()]


def analyze_design(design, aug, points: dict[str, np.ndarray], lags_s: np.ndarray | None = None,
                   sensors: bool = True, observer=None) -> dict[str, Any]:
    """results.json's ``engineering``: the margins of every break at every frozen point (``points``:
    name -> β), the worst of each break over the points, and the frozen poles' summary.  With an
    ``observer`` (tsdesign.lmi.observer) the loops are the observer-based law's
    (:func:`observer_frozen_loop`)."""
    sampled = (getattr(design, "constraints", None) or {}).get("sampled")
    T = None if sampled is None else float(sampled["sample_time_s"])
    loops = {}
    for fl in frozen_loops(design, aug, points, lags_s, observer):
        loops[fl.point] = (fl.closed_A, {"actuator": (fl.actuators, fl.input_names),
                                         **({"sensor": (fl.sensors, fl.sensor_names)} if sensors else {})})
    out = analyze_loops(loops, dt=T)
    lags = None if lags_s is None else [float(t) for t in lags_s]
    return {**{k: out[k] for k in ("points", "loops", "worst", "poles")}, "actuator_lags_s": lags,
            "method": out["method"] + ("; the observer-based law (docs/observer.md)" if observer is not None else ""),
            "sample_time_s": T}


def analyze_loops(loops: dict[str, tuple[np.ndarray, dict[str, tuple[tuple, tuple[str, ...]]]]],
                  method: str | None = None, dt: float | None = None) -> dict[str, Any]:
    """The verdict of frozen loops given as state space: ``loops`` maps a point's name to (the
    closed loop's A, {kind: ((A, B, C, D) of L at that break, its channels' names)}), kind
    "actuator" or "sensor".  The margins of every break at every point (loop at a time and all
    channels at once), the worst of each break over the points, the frozen poles' summary.
    ``dt``: the loops are discrete-time at that period (a sampled law): responses on the unit
    circle up to the Nyquist frequency, poles summarised by their s-plane equivalents ln z/dt."""
    from .analysis import pole_summary

    rows, poles = [], []
    for name, (closed_A, breaks) in loops.items():
        lam = np.linalg.eigvals(closed_A)
        if dt is None:
            stable = bool(np.max(lam.real) < 0)
        else:
            stable = bool(np.max(np.abs(lam)) < 1)
            lam = np.log(lam.astype(complex)) / dt
        poles.append(lam)
        w = frequency_grid(closed_A, dt=dt)
        for kind, (loop, names) in breaks.items():
            rows += _break_rows(loop, w, names, kind, name, stable, dt)
    worst: dict[str, dict[str, Any]] = {}
    for r in rows:
        for key in ("gain_margin_db", "phase_margin_deg", "disk_margin_db", "delay_margin_s"):
            cur = worst.setdefault(r["break"], {})
            v = abs(r[key]) if key == "phase_margin_deg" else r[key]
            if key not in cur or v < cur[key]:
                cur[key] = v
                cur[f"{key}_point"] = r["point"]
    return {"points": list(loops), "loops": rows, "worst": worst,
            "poles": pole_summary(np.concatenate(poles)) if poles else {},
            "method": (method or ("frozen loops: loop at a time (1/S_jj - 1), all loops (disk margin, mu upper "
                                  "bound with diagonal scaling; the same delay in every channel), frequency grid "
                                  "refined at crossings"))
            + ("" if dt is None else f"; sampled-data loops at the law's period {dt:g} s (ZOH), on the unit "
                                     "circle up to the Nyquist frequency")}


def noise_to_command(design, aug, points: dict[str, np.ndarray],
                     errors: dict[str, tuple[float, str]] | None = None) -> list[dict[str, Any]]:
    """For each sensed state with a typical error σ (``errors``: the plant model's ``[sensors]``;
    None: :data:`SENSOR_ERRORS`):
    the surface command the law's proportional path K₁ makes of it, |K₁[j, k]| σ, the largest over
    the frozen points, per input (SI; the integrators' slower response to a bias is not in it)."""
    errors = SENSOR_ERRORS if errors is None else errors
    states, inputs = aug.ts_model.state_names, aug.ts_model.input_names
    rows = []
    Ks = {name: design.gains(np.asarray(b, float))[0] for name, b in points.items()}
    for k, s in enumerate(states):
        if s not in errors:
            continue
        sigma, basis = errors[s]
        for j, u in enumerate(inputs):
            vals = {p: abs(K[j, k]) * sigma for p, K in Ks.items()}
            p = max(vals, key=vals.get)
            rows.append({"sensor": s, "error_SI": sigma, "basis": basis, "input": u, "command_SI": vals[p],
                         "point": p})
    return rows


def noise_rms(loops: list[FrozenLoop], errors: dict[str, tuple[float, str]],
              time_constants: dict[str, float]) -> list[dict[str, Any]]:
    """The RMS command each sensor's noise makes through the closed loop (docs/margins.md, "Noise
    to command"): the sensed state j carries first-order noise of variance σ_j² and correlation
    time τ_j (``time_constants``; sensors without one are left out), n_j' = −n_j/τ_j + √(2/τ_j) σ_j w;
    with the loop closed at the sensor break, q' = A_cl q + B_s n and u_c = (C_u + D_u C_s) q + D_u n,
    the stationary covariance of (q, n_j) (a Lyapunov equation) gives each command's variance.  The
    largest over the frozen loops, per sensor and input (SI).  Continuous loops only."""
    from .analysis import first_order_noise_covariance

    rows: dict[tuple[str, str], dict[str, Any]] = {}
    for fl in loops:
        if fl.sample_time_s is not None or fl.sensor_command is None:
            continue
        As, Bs, mCs, _ = fl.sensors
        Cs = -mCs
        A_cl = As + Bs @ Cs
        if np.max(np.linalg.eigvals(A_cl).real) >= 0:
            continue  # an unstable frozen loop has no stationary noise (its margins say so)
        Cu, Du = fl.sensor_command
        Cq = Cu + Du @ Cs
        for j, s in enumerate(fl.sensor_names):
            if s not in errors or s not in time_constants:
                continue
            sigma, basis = errors[s][:2]
            tau = float(time_constants[s])
            S = first_order_noise_covariance(A_cl, Bs[:, j], sigma, tau)
            C = np.hstack([Cq, Du[:, j:j + 1]])
            rms = np.sqrt(np.maximum(np.diag(C @ S @ C.T), 0.0))
            for k, u in enumerate(fl.input_names):
                key = (s, u)
                if key not in rows or rms[k] > rows[key]["rms_SI"]:
                    rows[key] = {"sensor": s, "input": u, "sigma_SI": sigma, "tau_s": tau, "basis": basis,
                                 "rms_SI": float(rms[k]), "point": fl.point}
    return list(rows.values())


def loop_figures(loops: list[dict[str, Any]]) -> dict[str, float]:
    """The smallest of each margin over every break and point (a one-line verdict's figures)."""
    out = {}
    for key in ("gain_margin_db", "phase_margin_deg", "disk_margin_db", "delay_margin_s"):
        vals = [abs(r[key]) if key == "phase_margin_deg" else r[key] for r in loops]
        out[key] = float(min(vals)) if vals else math.inf
    return out


def reference_noise(design, aug, points: dict[str, np.ndarray], output: str, sigma: float, tau_s: float,
                    basis: str) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """A sensor error that reaches the law through its reference instead of its state (a glide
    deviation making the glide height, landing.glide_reference = "deviation";
    docs/decisions/autoland_ils.md): the error on the reference r of the tracked ``output``, through
    the frozen closed loop from r (:func:`tsdesign.lmi.analysis.frozen_closed_loop`, the design
    model's loop) and the command u_c = K ξ + N r.  Returns (``noise_rms``-like rows, the RMS command
    of first-order noise of σ and τ: a Lyapunov equation as in :func:`noise_rms`;
    ``noise_to_command``-like rows, the steady command of the error held at σ: (N − K A⁻¹B)σ), the
    largest over ``points`` per input (SI), each row's ``sensor`` the output and ``path``
    "reference"."""
    from .analysis import first_order_noise_covariance, frozen_closed_loop

    outputs = list(aug.output_names)
    if output not in outputs:
        raise InvalidInput(f"reference_noise: {output!r} is not a tracked output {outputs}")
    j = int(np.flatnonzero(aug.Er[outputs.index(output)])[0])  # the exogenous input that is this reference
    rms: dict[str, dict[str, Any]] = {}
    held: dict[str, dict[str, Any]] = {}
    names = aug.ts_model.input_names
    for name, beta in points.items():
        A, B, _, _ = frozen_closed_loop(design, aug, beta)
        if np.max(np.linalg.eigvals(A).real) >= 0:
            continue
        K, N = design.gains(np.asarray(beta, float))
        Nr = (N @ aug.Er)[:, j]
        S = first_order_noise_covariance(A, B[:, j], sigma, tau_s)
        Ku = np.hstack([K, Nr[:, None]])  # u_c = K ξ + N r on (ξ, n)
        var = np.einsum("ij,jk,ik->i", Ku, S, Ku)
        steady = (Nr - K @ np.linalg.solve(A, B[:, j])) * sigma  # ξ at rest: −A⁻¹B σ
        for k, u in enumerate(names):
            v = float(np.sqrt(max(var[k], 0.0)))
            if u not in rms or v > rms[u]["rms_SI"]:
                rms[u] = {"sensor": output, "input": u, "sigma_SI": sigma, "tau_s": tau_s, "basis": basis,
                          "rms_SI": v, "point": name, "path": "reference"}
            c = float(abs(steady[k]))
            if u not in held or c > held[u]["command_SI"]:
                held[u] = {"sensor": output, "error_SI": sigma, "basis": basis, "input": u, "command_SI": c,
                           "point": name, "path": "reference"}
    return list(rms.values()), list(held.values())
