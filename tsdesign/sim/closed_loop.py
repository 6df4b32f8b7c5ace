"""Closed-loop simulation of a scheduled model-reference controller on a
nonlinear plant, with actuators, saturation and anti-windup.

The control law is [C] eq. (14)::

    u = u0(p) + K1(p)(x − x0(p)) + K2(p)(x_m − x_m0) + K3(p) e_i + N(p)(r − y0)

with x_m0 = y0 (the outputs at the initial condition), the reference model
ẋ_m = A_m x_m + B_m r, y_m = C_m x_m + D_m r, and the integral state
ė_i = y − y_m.  ``K(p) = [K1 K2 K3]`` and ``N(p)`` come from a
:class:`ScheduledLaw`: the PDC blend Σβ_j(p)K_j of a :class:`~tsdesign.lmi.Design`
(:class:`PDCLaw`, non-PDC designs included through ``Design.gains``) or the
interpolated gains of a classical gain schedule (:class:`GainScheduledLaw`).
The integral is of the error and the scheduled gain multiplies it
(``K3(p)·∫e``, as in eq. 14 — not ``∫K3(p)e``); both designs use this form.

Actuators are the plant's (:class:`~tsdesign.aircraft.actuators.ActuatorSet`):
position limits clip the command, first-order lag with a rate limit, lag-free
channels pass the clipped command.

Anti-windup (conditional integration, "clamping"): integral channel k is
frozen (ė_k = 0) while some actuator j is commanded beyond a position limit
and the integral's contribution K3[j, k]·ė_k would push it further beyond
that limit.  Rate limiting does not freeze the integral.

Validity monitoring: the premises p(x) are recorded with a flag where they
leave the TS model's box (the weights are then held at the box edge, TPtool's
rule), and the weights β(t) are recorded so that |β̇| can be compared with
the φ of a T1-phi/nonPDC-phi certificate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..aircraft.base import NonlinearModel, Trim
from ..errors import OutOfValidityDomain
from ..progress import progress_bar

__all__ = ["Schedule", "PDCLaw", "TrimOffsets", "GainScheduledLaw", "ClosedLoopResult", "closed_loop"]


@dataclass
class Schedule:
    """The law's matrices at one state."""

    K: np.ndarray
    N: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    beta: np.ndarray | None = None
    p: np.ndarray | None = None
    outside: bool = False


class PDCLaw:
    """Gains blended by the TS weights: K(β) = Σβ_j K_j (or F(β)X(β)⁻¹ for a
    non-PDC design), offsets x0(p), u0(p) of the TS model ([C] eq. 14).

    Parameters
    ----------
    gains : Design, or a callable β -> (K, N)
        A :class:`~tsdesign.lmi.Design` (its ``gains``) or any blend, e.g.
        the vertex-blend baseline.
    ts_model : TSModel
        Premises, weights and offsets.
    offset : None, (x0, u0), or callable x -> (x0, u0)
        None: the TS model's x0(p), u0(p) ([C] eq. 14 as printed; zeros for
        a model without offsets).  A pair: fixed offsets (an LTI design about
        a trim).  A callable, e.g. :class:`TrimOffsets`: equilibria scheduled
        on the slow variables, as classical gain scheduling does.
    """

    def __init__(self, gains, ts_model, *, name: str = "PDC", offset=None):
        self.name = name
        self._gains = gains.gains if hasattr(gains, "gains") else gains
        self.ts = ts_model
        self.state_names = ts_model.state_names
        self._offset = offset

    def schedule(self, x_ts: np.ndarray, x_m: np.ndarray | None = None) -> Schedule:
        ts = self.ts
        if ts.modes:
            p = ts.premises(x_ts)
            out = bool(np.any(ts.outside(p)))
            beta = ts.weights(p, outside="clamp")
        else:
            p, out, beta = np.zeros(0), False, np.ones(1)
        K, N = self._gains(beta)
        if callable(self._offset):
            x0, u0 = self._offset(x_ts, x_m)
        elif self._offset is not None:
            x0, u0 = self._offset
        elif ts.offsets is not None:
            x0, u0 = ts.offset(p)
        else:
            x0, u0 = np.zeros(ts.n_states), np.zeros(ts.n_inputs)
        return Schedule(K, N, np.asarray(x0, float), np.asarray(u0, float), beta, p, out)


class TrimOffsets:
    """x0, u0 = the trim family interpolated (multilinear) at (V, h), held at
    the family's edge outside it.

    ``source="reference"`` (default) reads (V, h) from the reference-model
    state x_m (C_m = I: y_m = x_m), so x − x0 keeps the true V and h errors
    and the offsets move with the commanded flight condition (scheduling on
    the exogenous reference, free of the hidden coupling of Rugh & Shamma
    2000).  ``source="state"`` reads the measured V, h: then the V and h
    components of x − x0 vanish and only the integrators act on them."""

    def __init__(self, family, state_names: Sequence[str], *, speed: str = "V", altitude: str = "h",
                 source: str = "reference", reference_index: tuple[int, int] = (0, 1)):
        from scipy.interpolate import RegularGridInterpolator

        self.family = family
        grid = (np.asarray(family.airspeeds_m_s, float), np.asarray(family.altitudes_m, float))
        self._lo = np.array([g[0] for g in grid])
        self._hi = np.array([g[-1] for g in grid])
        self._fx = RegularGridInterpolator(grid, np.asarray(family.x, float))
        self._fu = RegularGridInterpolator(grid, np.asarray(family.u, float))
        names = tuple(state_names)
        self._iv, self._ih = names.index(speed), names.index(altitude)
        if source not in ("reference", "state"):
            raise ValueError(f"source must be 'reference' or 'state', got {source!r}")
        self.source = source
        self._ref_idx = reference_index

    def __call__(self, x: np.ndarray, x_m: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        if self.source == "reference" and x_m is not None:
            v = np.array([x_m[self._ref_idx[0]], x_m[self._ref_idx[1]]])
        else:
            v = np.array([x[self._iv], x[self._ih]])
        q = np.clip(v, self._lo, self._hi)[None]
        return self._fx(q)[0], self._fu(q)[0]


class GainScheduledLaw:
    """Classical gain scheduling: K, N, x0, u0 tabulated on a grid of
    scheduling states and interpolated multilinearly (held at the grid edge
    outside it, which is flagged).

    Parameters
    ----------
    axes : dict name -> 1-D increasing array
        Scheduling states (names of ``state_names``) and their grids.
    K, N, x0, u0 : arrays with leading grid shape
    """

    def __init__(self, axes: dict[str, np.ndarray], K: np.ndarray, N: np.ndarray, x0: np.ndarray, u0: np.ndarray,
                 state_names: Sequence[str], *, name: str = "GS", offset=None):
        from scipy.interpolate import RegularGridInterpolator

        self.name = name
        self._offset = offset
        self.state_names = tuple(state_names)
        self.axes = {k: np.asarray(v, dtype=float) for k, v in axes.items()}
        missing = [k for k in self.axes if k not in self.state_names]
        if missing:
            raise ValueError(f"scheduling variables {missing} are not states {self.state_names}")
        self._idx = [self.state_names.index(k) for k in self.axes]
        grid = tuple(self.axes.values())
        gshape = tuple(a.size for a in grid)
        self.tables = {"K": np.asarray(K, float), "N": np.asarray(N, float), "x0": np.asarray(x0, float),
                       "u0": np.asarray(u0, float)}
        self._interp = {}
        for key, tab in self.tables.items():
            if tab.shape[:len(gshape)] != gshape:
                raise ValueError(f"{key} has shape {tab.shape}; its leading axes must be the grid {gshape}")
            self._interp[key] = (RegularGridInterpolator(grid, tab.reshape(gshape + (-1,)), method="linear"),
                                 tab.shape[len(gshape):])
        self._lo = np.array([a[0] for a in grid])
        self._hi = np.array([a[-1] for a in grid])

    def schedule(self, x_ts: np.ndarray, x_m: np.ndarray | None = None) -> Schedule:
        p = np.asarray(x_ts, float)[self._idx]
        out = bool(np.any((p < self._lo) | (p > self._hi)))
        pc = np.clip(p, self._lo, self._hi)[None]
        vals = {k: f(pc)[0].reshape(shape) for k, (f, shape) in self._interp.items()}
        x0, u0 = vals["x0"], vals["u0"]
        if callable(self._offset):
            x0, u0 = self._offset(x_ts, x_m)
        elif self._offset is not None:
            x0, u0 = self._offset
        return Schedule(vals["K"], vals["N"], np.asarray(x0, float), np.asarray(u0, float), None, p, out)

    @classmethod
    def from_schedule(cls, gs, *, offset=None, name: str = "GS") -> GainScheduledLaw:
        """From a :class:`~tsdesign.lmi.gain_scheduling.GainSchedule`."""
        return cls(gs.axes, gs.K, gs.N, gs.x0, gs.u0, gs.state_names, name=name, offset=offset)


@dataclass
class ClosedLoopResult:
    """Time histories of one closed-loop run (SI units)."""

    law: str
    t: np.ndarray
    x: np.ndarray
    u_command: np.ndarray
    u: np.ndarray
    x_m: np.ndarray
    y: np.ndarray
    y_m: np.ndarray
    e_i: np.ndarray
    r: np.ndarray
    beta: np.ndarray | None
    p: np.ndarray | None
    outside: np.ndarray
    saturated: np.ndarray
    frozen: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    y0: np.ndarray
    u_trim: np.ndarray
    limits: tuple[np.ndarray, np.ndarray]
    completed: bool = True
    message: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def metrics(self, *, settle_band: float = 0.02) -> dict[str, Any]:
        """Tracking, effort and validity figures (theorem1.md §5).

        Per output channel: IAE, ISE, ITAE of e = y − y_m; peak |e|; the
        overshoot of y past its final reference, relative to the commanded
        change; settling time (last entry into ±``settle_band`` of the change
        around the final reference); steady-state error y − r at the end;
        cross-coupling (peak |y − y0| of a channel that is never commanded).
        Effort: ∫‖u − u_trim‖², max |u̇| per input, fraction of time any
        command is beyond a position limit.  Empirical L2 gain
        ‖y − y_m‖₂ / ‖r − y0‖₂.  Validity: fraction of time outside the box,
        max |β̇_k|.
        """
        t = self.t
        e = self.y - self.y_m
        dt = np.diff(t)

        def integ(v):
            return float(np.sum(0.5 * (v[1:] + v[:-1]) * dt))

        chans = {}
        for k, name in enumerate(self.output_names):
            ek = e[:, k]
            r0, rf = self.r[0, k], self.r[-1, k]
            change = rf - r0
            yk = self.y[:, k]
            rec = {"IAE": integ(np.abs(ek)), "ISE": integ(ek**2), "ITAE": integ(t * np.abs(ek)),
                   "peak_error": float(np.max(np.abs(ek))), "steady_state_error": float(yk[-1] - rf)}
            if abs(change) > 0:
                over = (yk - rf) * np.sign(change)
                rec["overshoot_percent"] = float(max(0.0, over.max()) / abs(change) * 100)
                # the time of the last entry into the band (inf if it ends outside)
                out_idx = np.flatnonzero(np.abs(yk - rf) > settle_band * abs(change))
                if out_idx.size == 0:
                    rec["settling_time_s"] = float(t[0])
                elif out_idx[-1] == t.size - 1:
                    rec["settling_time_s"] = math.inf
                else:
                    rec["settling_time_s"] = float(t[out_idx[-1] + 1])
            else:
                rec["cross_coupling_peak"] = float(np.max(np.abs(yk - self.y0[k])))
            chans[name] = rec
        du = np.diff(self.u, axis=0) / dt[:, None]
        dev = self.u - self.u_trim
        rnorm = math.sqrt(integ(np.sum((self.r - self.y0) ** 2, axis=1)))
        enorm = math.sqrt(integ(np.sum(e**2, axis=1)))
        out: dict[str, Any] = {
            "law": self.law, "completed": self.completed, "message": self.message,
            "duration_s": float(t[-1] - t[0]), "channels": chans,
            "effort_integral": integ(np.sum(dev**2, axis=1)),
            "max_input_rate": {n: float(np.max(np.abs(du[:, j]))) if du.size else 0.0
                               for j, n in enumerate(self.input_names)},
            "max_input_deviation": {n: float(np.max(np.abs(dev[:, j]))) for j, n in enumerate(self.input_names)},
            "saturated_fraction": float(np.mean(np.any(self.saturated, axis=1))),
            "integrator_frozen_fraction": float(np.mean(np.any(self.frozen, axis=1))),
            "empirical_l2_gain": enorm / rnorm if rnorm > 0 else None,
            "outside_box_fraction": float(np.mean(self.outside)),
        }
        if self.beta is not None and self.beta.shape[1] > 1:
            db = np.diff(self.beta, axis=0) / dt[:, None]
            out["max_abs_beta_rate"] = float(np.max(np.abs(db)))
        return out


def closed_loop(
    plant: NonlinearModel,
    law,
    reference_model,
    *,
    outputs: Sequence[str],
    trim: Trim,
    reference: Callable[[float], np.ndarray],
    t_final: float,
    dt: float = 0.02,
    sample_time: float | None = None,
    anti_windup: bool = True,
    wind: Callable[[float], np.ndarray] | None = None,
    progress: bool | None = None,
) -> ClosedLoopResult:
    """Fly the nonlinear plant under a scheduled model-reference law.

    Parameters
    ----------
    plant : NonlinearModel
        With ``actuators`` (position limits relative to trim where the model
        says so).
    law : PDCLaw or GainScheduledLaw
    reference_model : ReferenceModel
    outputs : state names of the tracked outputs y (the reference model's order)
    trim : Trim
        The initial condition (x, u); y0 = x_m0 = y(trim).
    reference : callable t -> r (e.g. :class:`~tsdesign.sim.references.RampSequence`)
    t_final, dt : float
        Duration and RK4 step (s).
    sample_time : float, optional
        Zero-order-hold controller at this period (a multiple of ``dt``);
        None evaluates the law continuously (at every RK4 stage).
    anti_windup : bool
        Conditional integration (module docstring).
    wind : callable t -> wind vector, optional
        Passed to ``plant.derivatives`` (e.g. :func:`~tsdesign.sim.references.one_minus_cosine_gust`);
        the F-16 model takes none and refuses it.

    Returns
    -------
    ClosedLoopResult
        A run that leaves the plant's envelope stops there with
        ``completed=False`` and the reason in ``message``.
    """
    names = plant.state_names
    try:
        yi = [names.index(s) for s in outputs]
        ti = [names.index(s) for s in law.state_names]
    except ValueError as exc:
        raise ValueError(f"outputs/law states must be plant states {names}: {exc}") from None
    act = plant.actuators
    if act is None:
        raise ValueError("the plant has no actuator models (plant.actuators is None)")
    lo, hi = act.limits(trim.u)
    Am, Bm, Cm, Dm = (np.asarray(reference_model.A_m), np.asarray(reference_model.B_m),
                      np.asarray(reference_model.C_m), np.asarray(reference_model.D_m))
    n, m = len(names), len(plant.input_names)
    nm, ny = Am.shape[0], len(yi)
    if Cm.shape[0] != ny:
        raise ValueError(f"the reference model has {Cm.shape[0]} outputs, outputs lists {ny}")
    x_init = np.asarray(trim.x, float)
    y0 = x_init[yi].copy()
    # x_m0 = y0 ([C] §3.3 with C_m = I); general C_m: least squares
    xm0 = np.linalg.lstsq(Cm, y0, rcond=None)[0]
    nts = len(ti)
    if sample_time is not None:
        ratio = sample_time / dt
        if sample_time <= 0 or abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(f"sample_time must be a positive multiple of dt={dt}, got {sample_time}")
        hold_steps = int(round(ratio))
    else:
        hold_steps = 0

    def command(z, t):
        x, xm, ei = z[:n], z[n + m:n + m + nm], z[n + m + nm:]
        sch = law.schedule(x[ti], xm)
        K = sch.K
        xi = np.concatenate([x[ti] - sch.x0, xm - xm0, ei])
        r = reference(t)
        u = sch.u0 + K @ xi + sch.N @ (r - y0)
        return u, sch, r

    def rhs(t, z, held=None):
        x, d, xm = z[:n], z[n:n + m], z[n + m:n + m + nm]
        if held is None:
            u_cmd, sch, r = command(z, t)
        else:
            u_cmd, sch = held
            r = reference(t)
        u = act.output(d, u_cmd, lo, hi)
        dx = plant.derivatives(t, x, u) if wind is None else plant.derivatives(t, x, u, wind(t))
        dd = act.rates(d, u_cmd, lo, hi)
        dxm = Am @ xm + Bm @ r
        y = x[yi]
        de = y - (Cm @ xm + Dm @ r)
        frozen = np.zeros(ny, dtype=bool)
        if anti_windup:
            K3 = sch.K[:, nts + nm:]
            push = K3 * de[None, :]
            sat_hi = u_cmd > hi
            sat_lo = u_cmd < lo
            frozen = np.any((sat_hi[:, None] & (push > 0)) | (sat_lo[:, None] & (push < 0)), axis=0)
            de = np.where(frozen, 0.0, de)
        return np.concatenate([dx, dd, dxm, de]), frozen

    z = np.concatenate([x_init, np.asarray(trim.u, float), xm0, np.zeros(ny)])
    steps = int(math.ceil(t_final / dt - 1e-9))
    T = np.zeros(steps + 1)
    Z = np.zeros((steps + 1, z.size))
    U_cmd = np.zeros((steps + 1, m))
    U = np.zeros((steps + 1, m))
    R = np.zeros((steps + 1, ny))
    P: list[np.ndarray] = []
    B: list[np.ndarray] = []
    OUT = np.zeros(steps + 1, dtype=bool)
    SAT = np.zeros((steps + 1, m), dtype=bool)
    FRZ = np.zeros((steps + 1, ny), dtype=bool)
    completed, message = True, ""
    held = None
    bar = progress_bar(steps, progress, unit="step", desc=f"closed loop ({law.name})")
    k_done = 0
    for k in range(steps + 1):
        t = k * dt
        if hold_steps:  # the law runs at the sample instants only
            if k % hold_steps == 0:
                held = command(z, t)[:2]
            u_cmd, sch = held
            r = reference(t)
        else:
            u_cmd, sch, r = command(z, t)
        T[k], Z[k], U_cmd[k], R[k] = t, z, u_cmd, r
        U[k] = act.output(z[n:n + m], u_cmd, lo, hi)
        P.append(sch.p if sch.p is not None else np.zeros(0))
        B.append(sch.beta if sch.beta is not None else np.zeros(0))
        OUT[k] = sch.outside
        SAT[k] = (u_cmd > hi) | (u_cmd < lo)
        k_done = k
        if k == steps:
            break
        h = held if hold_steps else None
        try:
            k1, FRZ[k] = rhs(t, z, (u_cmd, sch))  # the law at (t, z) was just evaluated
            k2, _ = rhs(t + dt / 2, z + dt / 2 * k1, h)
            k3, _ = rhs(t + dt / 2, z + dt / 2 * k2, h)
            k4, _ = rhs(t + dt, z + dt * k3, h)
        except OutOfValidityDomain as exc:
            completed, message = False, f"stopped at t = {t:.3f} s: {exc}"
            break
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(z)):
            completed, message = False, f"stopped at t = {t:.3f} s: non-finite state"
            break
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    sl = slice(0, k_done + 1)
    Zs = Z[sl]
    X = Zs[:, :n]
    Xm = Zs[:, n + m:n + m + nm]
    Rs = R[sl]
    Y = X[:, yi]
    Ym = Xm @ Cm.T + Rs @ Dm.T
    beta = np.array(B[:k_done + 1]) if B and B[0].size else None
    pp = np.array(P[:k_done + 1]) if P and P[0].size else None
    return ClosedLoopResult(
        law=law.name, t=T[sl], x=X, u_command=U_cmd[sl], u=U[sl], x_m=Xm, y=Y, y_m=Ym,
        e_i=Zs[:, n + m + nm:], r=Rs, beta=beta, p=pp, outside=OUT[sl], saturated=SAT[sl], frozen=FRZ[sl],
        state_names=tuple(names), input_names=tuple(plant.input_names), output_names=tuple(outputs), y0=y0,
        u_trim=np.asarray(trim.u, float), limits=(lo, hi), completed=completed, message=message,
        info={"dt": dt, "sample_time": sample_time, "anti_windup": anti_windup, "wind": wind is not None},
    )
