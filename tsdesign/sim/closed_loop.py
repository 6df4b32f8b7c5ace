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

Anti-windup (``anti_windup``): back-calculation (the default) adds
K3⁺(sat(u_c) − u_c)/T_t to ė_i, so K3·e_i is driven back towards the limits
with the tracking time T_t; conditional integration ("clamp") freezes
channel k (ė_k = 0) while some actuator j is commanded beyond a position
limit and K3[j, k]·ė_k would push it further.  Rate limiting acts on neither.
Back-calculation is continuous in the state, clamping is not: with the
lag-free F-16 throttle at idle, clamping switches the integrators on and off
and the integration does not converge, back-calculation converges and flies
(README, "Closing the loop").

Integration (what makes a verdict trustworthy): classical RK4 whose step
is chosen by the solver, not by the recipe.  Every output interval ``dt``
is split into k substeps with h = dt/k ≤ ``safety``·2.785/ρ, ρ the spectral
radius of the finite-difference Jacobian of the whole closed-loop right-hand
side (plant, actuators, law with its position limits removed, reference
model, integrators), re-evaluated every ``jacobian_interval`` seconds —
so a loop with 1000 rad/s poles is integrated stably at any ``dt``.  Every
run is then repeated with every step halved; it is reported only when the
two agree (outputs within ``rtol`` of the peak tracking error, or the same
envelope exit within two output intervals).  Otherwise the steps are halved
again, up to ``max_refinements`` times.  When RK4 was the automatic choice
(``method="auto"``, a continuous law) and its halvings never agree, the run is
flown again by LSODA with its own check (a tenth of the tolerance per
refinement); a run that never agrees either way is reported as
``not converged``.  The law is evaluated at every RK4 stage
(continuous) or at the sample instants (ZOH, ``sample_time``): the sample
period belongs to the controller, the integration step to the solver.

Validity monitoring: the premises p(x) are recorded with a flag where they
leave the TS model's box (the weights are then held at the box edge, TPtool's
rule), and the weights β(t) are recorded so that |β̇| can be compared with
the φ of a T1-phi/nonPDC-phi certificate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..aircraft.base import NonlinearModel, Trim
from ..errors import InvalidInput, OutOfValidityDomain
from ..polytope.actuators import POSITION_SUFFIX
from ..progress import progress_bar
from .closed_loop_result import ClosedLoopResult, RunStatus
from .integrators import RK4_REAL_STABILITY, rk4_step
from .laws import ScheduledLaw
from .references import StateReference

__all__ = ["ANTI_WINDUP", "ClosedLoopResult", "IntegrationSettings", "RunStatus", "closed_loop"]

ANTI_WINDUP = ("clamp", "back-calculation", "none")


@dataclass(frozen=True)
class IntegrationSettings:
    """How :func:`closed_loop` chooses and checks its integration steps (module docstring).

    safety : h·ρ ≤ safety·2.785 (RK4's real-axis stability bound)
    jacobian_interval_s : how often ρ is re-evaluated (s)
    max_step_s : an upper bound on h (s); None: the output interval
    rtol : agreement of the halved-step run, relative to each output's peak
        tracking error (with a floor of 1e-3 of its commanded change and 1e-6 absolute)
    max_refinements : halvings tried before a run is called not converged
    max_substeps : substeps per output interval beyond which the run is refused as too stiff
    method : "auto" (RK4, or LSODA for a continuous law whose loop needs more than
        ``stiff_substeps`` RK4 substeps per output interval at the start), "rk4" or "lsoda"
    lsoda_rtol : LSODA's relative tolerance; the check re-runs it at a tenth (atol 1e-2 of it
        per state, scaled by the initial magnitude)
    lsoda_max_steps, rk4_hold_s : LSODA steps per output interval beyond which the interval and the
        next ``rk4_hold_s`` seconds are integrated by RK4 substeps instead (chattering on a limit)
    """

    method: str = "auto"
    safety: float = 0.5
    jacobian_interval_s: float = 0.25
    stiff_substeps: int = 4
    lsoda_rtol: float = 1e-6
    lsoda_max_steps: int = 200
    rk4_hold_s: float = 1.0
    max_step_s: float | None = None
    rtol: float = 0.01
    max_refinements: int = 2
    max_substeps: int = 20000

    def cadence(self, dt: float) -> tuple[int, float]:
        """(output intervals between two evaluations of ρ, the largest step allowed) at output interval dt."""
        every = max(1, int(round(self.jacobian_interval_s / dt))) if dt > 0 else 1
        return every, self.max_step_s if self.max_step_s is not None else dt

    def __post_init__(self) -> None:
        if not 0 < self.safety <= 1:
            raise InvalidInput(f"IntegrationSettings.safety must be in (0, 1], got {self.safety}")
        if not self.rtol > 0:
            raise InvalidInput(f"IntegrationSettings.rtol must be > 0, got {self.rtol}")
        if self.method not in ("auto", "rk4", "lsoda"):
            raise InvalidInput(f"IntegrationSettings.method must be 'auto', 'rk4' or 'lsoda', got {self.method!r}")
        if self.max_refinements < 1:
            raise InvalidInput(f"IntegrationSettings.max_refinements must be >= 1, got {self.max_refinements}")


def _least_squares(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares solution of A x = b (``np.linalg.lstsq``).  A
    well-conditioned 2×2 A (the K3 of two inputs and two tracked outputs, at every
    integration stage of the back-calculation) is solved by Cramer's rule, the same x
    at a tenth of the cost; anything else, or a determinant near round-off, goes to lstsq."""
    if A.shape == (2, 2):
        (a, c), (d, e) = A.tolist()
        det = a * e - c * d
        if abs(det) > 1e-10 * (a * a + c * c + d * d + e * e):
            b0, b1 = b.tolist()
            return np.array([(e * b0 - c * b1) / det, (a * b1 - d * b0) / det])
    return np.linalg.lstsq(A, b, rcond=None)[0]


class _Loop:
    """The closed-loop right-hand side on z = [x, d, x_m, e_i] (plant state, actuator
    states, reference-model state, output-error integrals)."""

    def __init__(self, plant, law, reference_model, outputs, trim, reference, anti_windup, wind,
                 tracking_time_s=1.0, sensor=None):
        names = plant.state_names
        # the law may also read the actuator positions (a design model with actuator lags)
        law_names = tuple(names) + tuple(u + POSITION_SUFFIX for u in plant.input_names)
        try:
            self.yi = [names.index(s) for s in outputs]
            self.ti = [law_names.index(s) for s in law.state_names]
        except ValueError as exc:
            raise InvalidInput(f"outputs must be plant states {names} and law states plant states or actuator "
                             f"positions {law_names[len(names):]}: {exc}") from None
        self.act = plant.actuators
        if self.act is None:
            raise InvalidInput("the plant has no actuator models (plant.actuators is None)")
        self.plant, self.law, self.reference, self.wind = plant, law, reference, wind
        self.sensor = sensor  # (t, x) -> the plant state as the law and the guidance see it (None: x itself)
        # a guidance reference reads the plant state too
        self.state_reference = isinstance(reference, StateReference)
        self.end: Callable[[float, np.ndarray], str | None] | None = None
        self.lo, self.hi = self.act.limits(trim.u)
        self.Am, self.Bm, self.Cm, self.Dm = (np.asarray(reference_model.A_m, float),
                                              np.asarray(reference_model.B_m, float),
                                              np.asarray(reference_model.C_m, float),
                                              np.asarray(reference_model.D_m, float))
        self.n, self.m = len(names), len(plant.input_names)
        self.nm, self.ny = self.Am.shape[0], len(self.yi)
        if self.Cm.shape[0] != self.ny:
            raise InvalidInput(f"the reference model has {self.Cm.shape[0]} outputs, outputs lists {self.ny}")
        x_init = np.asarray(trim.x, float)
        self.y0 = x_init[self.yi].copy()
        # x_m0 = y0 ([C] §3.3 with C_m = I); general C_m: least squares
        self.xm0 = np.linalg.lstsq(self.Cm, self.y0, rcond=None)[0]
        self.nts = len(self.ti)
        self.anti_windup = {True: "clamp", False: "none"}.get(anti_windup, anti_windup)
        if self.anti_windup not in ANTI_WINDUP:
            raise InvalidInput(f"anti_windup must be one of {ANTI_WINDUP} (or True = 'clamp', False = 'none'), "
                             f"got {anti_windup!r}")
        if not (tracking_time_s > 0 and math.isfinite(tracking_time_s)):
            raise InvalidInput(f"tracking_time_s (back-calculation) must be a positive number of seconds, "
                             f"got {tracking_time_s}")
        self.tracking_time_s = float(tracking_time_s)
        self.z0 = np.concatenate([x_init, np.asarray(trim.u, float), self.xm0, np.zeros(self.ny)])

    def seen(self, t: float, z: np.ndarray) -> np.ndarray:
        """z with the plant state replaced by what the sensor reports (z itself without one)."""
        if self.sensor is None:
            return z
        zs = z.copy()
        zs[:self.n] = self.sensor(t, z[:self.n])
        return zs

    def _r(self, t: float, zs: np.ndarray) -> np.ndarray:
        return self.reference(t, zs[:self.n]) if self.state_reference else self.reference(t)

    def r(self, t: float, z: np.ndarray) -> np.ndarray:
        """The reference at (t, z): r(t), or r(t, x) for a guidance reference (x as sensed)."""
        return self._r(t, self.seen(t, z))

    def command(self, z, t):
        """(u_cmd, schedule) of the law at (t, z) (the state as sensed)."""
        zs = self.seen(t, z)
        return self._command(zs, t, self._r(t, zs))

    def _command(self, z, t, r):
        n, m, nm = self.n, self.m, self.nm
        xs, xm, ei = z[:n + m][self.ti], z[n + m:n + m + nm], z[n + m + nm:]  # z[:n+m] = [x, actuator states]
        sch = self.law.schedule(xs, xm)
        xi = np.concatenate([xs - sch.x0, xm - self.xm0, ei])
        return sch.u0 + sch.K @ xi + sch.N @ (r - self.y0), sch

    def rhs(self, t, z, held=None, limits=None):
        """(ż, frozen integrators); ``held`` = (u_cmd, schedule) of a ZOH law."""
        n, m, nm = self.n, self.m, self.nm
        lo, hi = (self.lo, self.hi) if limits is None else limits
        x, d, xm = z[:n], z[n:n + m], z[n + m:n + m + nm]
        zs = self.seen(t, z)  # the law, the guidance and the output-error integrals read the sensed state
        r = self._r(t, zs)  # once per call: the law and the reference model read the same r
        u_cmd, sch = self._command(zs, t, r) if held is None else held
        u = self.act.output(d, u_cmd, lo, hi)
        dx = self.plant.derivatives(t, x, u) if self.wind is None else self.plant.derivatives(t, x, u, self.wind(t))
        dd = self.act.rates(d, u_cmd, lo, hi)
        dxm = self.Am @ xm + self.Bm @ r
        de = zs[:n][self.yi] - (self.Cm @ xm + self.Dm @ r)
        frozen = np.zeros(self.ny, dtype=bool)
        if self.anti_windup == "clamp":
            push = sch.K[:, self.nts + nm:] * de[None, :]
            frozen = np.any(((u_cmd > hi)[:, None] & (push > 0)) | ((u_cmd < lo)[:, None] & (push < 0)), axis=0)
            de = np.where(frozen, 0.0, de)
        elif self.anti_windup == "back-calculation":
            excess = np.minimum(np.maximum(u_cmd, lo), hi) - u_cmd  # position-limit excess (0 inside)
            if excess.any():
                K3 = sch.K[:, self.nts + nm:]
                # drive K3 e_i towards the limit with time constant T_t: K3 de_aw = excess / T_t
                de = de + _least_squares(K3, excess) / self.tracking_time_s
                frozen = np.abs(K3.T @ excess) > 0.0
        return np.concatenate([dx, dd, dxm, de]), frozen

    def spectral_radius(self, t, z, held) -> float:
        """ρ of the forward-difference Jacobian of ż(z), position limits removed (the
        stiffest the loop can be when no actuator saturates)."""
        free = (np.full(self.m, -np.inf), np.full(self.m, np.inf))
        f0, _ = self.rhs(t, z, held, free)
        J = np.empty((z.size, z.size))
        for k in range(z.size):
            step = 1e-7 * max(1.0, abs(z[k]))
            zk = z.copy()
            zk[k] += step
            J[:, k] = (self.rhs(t, zk, held, free)[0] - f0) / step
        return float(np.max(np.abs(np.linalg.eigvals(J)))) if np.all(np.isfinite(J)) else math.inf


class _Record:
    """The output-grid histories of one run."""

    def __init__(self, loop: _Loop, times: np.ndarray):
        steps = times.size - 1
        self.loop, self.times = loop, times
        m = loop.m
        self.Z = np.zeros((steps + 1, loop.z0.size))
        self.U_cmd = np.zeros((steps + 1, m))
        self.U = np.zeros((steps + 1, m))
        self.R = np.zeros((steps + 1, loop.ny))
        self.P: list[np.ndarray] = []
        self.B: list[np.ndarray] = []
        self.OUT = np.zeros(steps + 1, dtype=bool)
        self.SAT = np.zeros((steps + 1, m), dtype=bool)
        self.FRZ = np.zeros((steps + 1, loop.ny), dtype=bool)

    def put(self, k: int, z: np.ndarray, u_cmd: np.ndarray, sch) -> None:
        loop, n, m = self.loop, self.loop.n, self.loop.m
        t = float(self.times[k])
        self.Z[k], self.U_cmd[k], self.R[k] = z, u_cmd, loop.r(t, z)
        self.U[k] = loop.act.output(z[n:n + m], u_cmd, loop.lo, loop.hi)
        self.P.append(sch.p if sch.p is not None else np.zeros(0))
        self.B.append(sch.beta if sch.beta is not None else np.zeros(0))
        self.OUT[k] = sch.outside
        self.SAT[k] = (u_cmd > loop.hi) | (u_cmd < loop.lo)

    def result(self, k_done: int, how: str, message: str, **extra: Any) -> dict[str, Any]:
        sl = slice(0, k_done + 1)
        return {"how": how, "message": message, "k_done": k_done, "Z": self.Z[sl], "U_cmd": self.U_cmd[sl],
                "U": self.U[sl], "R": self.R[sl], "P": self.P[:k_done + 1], "B": self.B[:k_done + 1],
                "OUT": self.OUT[sl], "SAT": self.SAT[sl], "FRZ": self.FRZ[sl], **extra}


def _fly(loop: _Loop, times: np.ndarray, hold_steps: int, settings: IntegrationSettings, refine: int,
         schedule: list[int], bar) -> dict[str, Any]:
    """RK4 over ``times`` with k = refine·k_auto substeps per interval;
    ``schedule`` holds the k_auto already chosen (extended here)."""
    dt = float(times[1] - times[0]) if times.size > 1 else 0.0
    steps = times.size - 1
    rec = _Record(loop, times)
    z = loop.z0.copy()
    held = None
    every, h_cap = settings.cadence(dt)
    stop, how, k_done = "", "completed", 0
    for k in range(steps + 1):
        t = float(times[k])
        if hold_steps:
            if k % hold_steps == 0:
                held = loop.command(z, t)
            u_cmd, sch = held
        else:
            u_cmd, sch = loop.command(z, t)
        rec.put(k, z, u_cmd, sch)
        k_done = k
        if k == steps:
            break
        h_held = held if hold_steps else None
        if k >= len(schedule):
            if k % every == 0 or not schedule:
                schedule.append(_substeps(loop, t, z, h_held, dt, h_cap, settings))
            else:
                schedule.append(schedule[-1])
        sub = refine * schedule[k]
        if sub > settings.max_substeps:
            stop, how = (f"stopped at t = {t:.3f} s: the loop needs {sub} substeps per {dt:g} s "
                         f"(more than {settings.max_substeps})"), "too stiff"
            break
        h = dt / sub

        def f(tt, zz, held_now=h_held):
            return loop.rhs(tt, zz, held_now)[0]

        try:
            k1, rec.FRZ[k] = loop.rhs(t, z, (u_cmd, sch))  # the law at (t, z) was just evaluated
            for q in range(sub):
                z = rk4_step(f, t + q * h, z, h, k1=k1 if q == 0 else None)
        except OutOfValidityDomain as exc:
            stop, how = f"stopped at t = {t:.3f} s: {exc}", "left envelope"
            break
        if not np.all(np.isfinite(z)):
            stop, how = f"stopped at t = {t:.3f} s: non-finite state", "non-finite"
            break
        if loop.end is not None and (why := loop.end(float(times[k + 1]), z[:loop.n])):
            u_end, s_end = loop.command(z, float(times[k + 1]))
            rec.put(k + 1, z, u_end, s_end)
            k_done, stop, how = k + 1, f"ended at t = {float(times[k + 1]):.3f} s: {why}", "ended"
            break
        if bar is not None:
            bar.update(1)
    used = schedule[:max(k_done, 1)]
    return rec.result(k_done, how, stop, h_min=dt / (refine * max(used)), h_max=dt / (refine * min(used)))


def _substeps(loop: _Loop, t: float, z: np.ndarray, held, dt: float, h_cap: float,
              settings: IntegrationSettings) -> int:
    """k with dt/k ≤ min(h_cap, safety·2.785/ρ)."""
    return substeps_for(loop.spectral_radius(t, z, held), dt, h_cap, settings)


def substeps_for(rho: float, dt: float, h_cap: float, settings: IntegrationSettings) -> int:
    """RK4 substeps k per output interval dt with dt/k ≤ min(h_cap, safety·2.785/ρ) for a
    loop of spectral radius ρ; a non-finite ρ (a non-finite Jacobian) gives
    ``max_substeps + 1``, which stops the run as too stiff (shared with
    :mod:`tsdesign.sim.batch`)."""
    if not math.isfinite(rho):
        return settings.max_substeps + 1
    h_max = min(h_cap, settings.safety * RK4_REAL_STABILITY / rho) if rho > 0 else h_cap
    return max(1, math.ceil(dt / h_max - 1e-9))


def _fly_lsoda(loop: _Loop, times: np.ndarray, rtol: float, settings: IntegrationSettings, refine: int,
               bar) -> dict[str, Any]:
    """LSODA (scipy; Adams, switching to BDF where the loop is stiff) with the
    continuous law inside the right-hand side, sampled on ``times`` from its
    dense output.  Where LSODA needs more than ``lsoda_max_steps`` steps for
    one output interval (a lag-free actuator chattering on a limit under a
    high-gain law), that interval and the next ``rk4_hold_s`` seconds are
    integrated by RK4 with spectral-radius substeps (times ``refine``), then
    LSODA restarts.  An envelope exit stops at the last accepted step."""
    from scipy.integrate import LSODA

    steps = times.size - 1
    dt = float(times[1] - times[0]) if steps else 0.0
    rec = _Record(loop, times)
    z = loop.z0.copy()
    atol = rtol * 1e-2 * np.maximum(1.0, np.abs(z))
    every, h_cap = settings.cadence(dt)
    hold = max(1, int(round(settings.rk4_hold_s / dt))) if dt > 0 else 1
    sub = 1

    def fun(t, zz):
        return loop.rhs(t, zz)[0]

    def record(k: int, zk: np.ndarray) -> None:
        u_cmd, sch = loop.command(zk, float(times[k]))
        rec.put(k, zk, u_cmd, sch)
        rec.FRZ[k] = loop.rhs(float(times[k]), zk, (u_cmd, sch))[1]

    k, how, stop, hs, rk4_until, solver, n_rk4 = 0, "completed", "", [], -1, None, 0
    try:
        record(0, z)
        while k < steps:
            t_k, t_next = float(times[k]), float(times[k + 1])
            if k < rk4_until:
                if (rk4_until - k) % every == 0:  # re-evaluate rho as the fixed-step path does
                    sub = refine * _substeps(loop, t_k, z, None, dt, h_cap, settings)
                if sub > settings.max_substeps:
                    stop, how = f"stopped at t = {t_k:.3f} s: over {settings.max_substeps} substeps", "too stiff"
                    break
                h = dt / sub
                for q in range(sub):
                    z = rk4_step(fun, t_k + q * h, z, h)
                hs.append(h)
                n_rk4 += 1
                solver = None
            else:
                if solver is None:
                    solver = LSODA(fun, t_k, z, float(times[-1]), rtol=rtol, atol=atol, max_step=10 * dt)
                n = 0
                while solver.t < t_next - 1e-12 and solver.status == "running" and n <= settings.lsoda_max_steps:
                    msg = solver.step()
                    n += 1
                    if solver.status == "failed":
                        raise FloatingPointError(f"the integrator failed ({msg})")
                    hs.append(solver.t - solver.t_old)
                if n > settings.lsoda_max_steps:  # chattering: this interval and the next ones by RK4
                    rk4_until, solver = k + hold - (hold % every), None  # rho is evaluated at entry
                    continue  # z is still the state at t_k
                z = solver.dense_output()(t_next) if solver.t > t_next else solver.y.copy()
            if not np.all(np.isfinite(z)):
                raise FloatingPointError("non-finite state")
            k += 1
            record(k, z)
            if loop.end is not None and (why := loop.end(float(times[k]), z[:loop.n])):
                stop, how = f"ended at t = {float(times[k]):.3f} s: {why}", "ended"
                break
            if bar is not None:
                bar.update(1)
    except OutOfValidityDomain as exc:
        stop, how = f"stopped at t = {times[min(k + 1, steps)]:.3f} s: {exc}", "left envelope"
    except FloatingPointError as exc:
        stop, how = f"stopped at t = {times[min(k + 1, steps)]:.3f} s: {exc}", "non-finite"
    return rec.result(k, how, stop, h_min=min(hs) if hs else 0.0, h_max=max(hs) if hs else 0.0,
                      rk4_intervals=n_rk4)


def _agreement(loop: _Loop, coarse: dict[str, Any], fine: dict[str, Any], rtol: float,
               dt: float) -> tuple[bool, float, str]:
    """Whether two runs tell the same story; (agree, worst relative difference, why not)."""
    if coarse["how"] != fine["how"]:
        return False, math.inf, f"the outcome changed ({coarse['how']} -> {fine['how']})"
    if coarse["how"] != "completed" and abs(coarse["k_done"] - fine["k_done"]) > 2:
        return False, math.inf, (f"the stop time moved by {abs(coarse['k_done'] - fine['k_done']) * dt:.3g} s")
    kk = min(coarse["k_done"], fine["k_done"]) + 1
    n, m, nm = loop.n, loop.m, loop.nm
    yc, yf = coarse["Z"][:kk, :n][:, loop.yi], fine["Z"][:kk, :n][:, loop.yi]
    ymf = fine["Z"][:kk, n + m:n + m + nm] @ loop.Cm.T + fine["R"][:kk] @ loop.Dm.T
    peak = np.max(np.abs(yf - ymf), axis=0)
    change = np.max(np.abs(fine["R"][:kk] - loop.y0), axis=0)
    scale = np.maximum(np.maximum(peak, 1e-3 * change), 1e-6 * (1.0 + np.abs(loop.y0)))
    worst = float(np.max(np.max(np.abs(yc - yf), axis=0) / scale))
    return worst <= rtol, worst, "" if worst <= rtol else f"outputs differ by {worst:.3g} of the tracking error"


def _units(layout, names) -> tuple[str, ...]:
    return tuple(layout.unit(n) for n in names) if layout is not None else ("",) * len(names)


def closed_loop(
    plant: NonlinearModel,
    law: ScheduledLaw,
    reference_model,
    *,
    outputs: Sequence[str],
    trim: Trim,
    reference: Callable[[float], np.ndarray],
    t_final: float,
    dt: float = 0.02,
    sample_time: float | None = None,
    anti_windup: bool | str = "back-calculation",
    tracking_time_s: float = 1.0,
    wind: Callable[[float], np.ndarray] | None = None,
    progress: bool | None = None,
    integration: IntegrationSettings | None = None,
    end: Callable[[float, np.ndarray], str | None] | None = None,
    sensor: Callable[[float, np.ndarray], np.ndarray] | None = None,
) -> ClosedLoopResult:
    """Fly the nonlinear plant under a scheduled model-reference law.

    Parameters
    ----------
    plant : NonlinearModel
        With ``actuators`` (position limits relative to trim where the model
        says so).
    law : ScheduledLaw (PDCLaw, GainScheduledLaw, ...)
    reference_model : ReferenceModel
    outputs : state names of the tracked outputs y (the reference model's order)
    trim : Trim
        The initial condition (x, u); y0 = x_m0 = y(trim).
    reference : callable t -> r (e.g. :class:`~tsdesign.sim.references.RampSequence`), or a
        :class:`~tsdesign.sim.references.StateReference` r(t, x) (guidance: the
        reference depends on where the aircraft is)
    t_final : float
        Duration (s).
    dt : float
        The output interval (s): the recorded time grid.  The integration
        steps are chosen inside it (module docstring), never larger.
    sample_time : float, optional
        Zero-order-hold controller at this period (a multiple of ``dt``);
        None evaluates the law continuously (at every RK4 stage).
    anti_windup : {"clamp", "back-calculation", "none"} or bool
        ``"back-calculation"`` (default, chosen by measurement on the F-16 manoeuvres: continuous,
        so the integration converges, and it flies T1-Q across the box where clamping does not).
        ``"clamp"`` (True): conditional integration per channel (module docstring).
        Back-calculation: ė_i = y − y_m + K3⁺(sat(u_c) − u_c)/T_t, which drives
        K3·e_i back to the limit with the tracking time constant T_t =
        ``tracking_time_s`` (Åström & Hägglund, Advanced PID Control, ISA 2006, §3.5).
        ``"none"`` (False).
        Conditional integration (module docstring).
    wind : callable t -> wind vector, optional
        Passed to ``plant.derivatives``; the F-16 model takes none and refuses it.
    integration : IntegrationSettings, optional
        Step selection and the convergence check.
    end : callable (t, x) -> str or None, optional
        Checked after every output interval; a non-empty string ends the run
        there with status ``"ended"`` and that reason (e.g. touchdown).  The
        convergence check then also requires the end time to agree within two
        output intervals.
    sensor : callable (t, x) -> x_seen, optional
        The plant state as the law, the guidance and the output-error
        integrals see it (e.g. heights and lateral positions from noisy ILS
        deviations, :class:`~tsdesign.landing.ils.ILSReceiver`); the plant
        flies its true state, and the result records the true state.

    Returns
    -------
    ClosedLoopResult
        ``status`` is one of :class:`RunStatus`; ``integration`` records the
        method, the step range, the refinements and the check's result.
    """
    settings = integration or IntegrationSettings()
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidInput(f"dt (the output interval) must be a positive number of seconds, got {dt}")
    if not (t_final > 0 and math.isfinite(t_final)):
        raise InvalidInput(f"t_final must be a positive number of seconds, got {t_final}")
    loop = _Loop(plant, law, reference_model, outputs, trim, reference, anti_windup, wind, tracking_time_s, sensor)
    loop.end = end
    if sample_time is not None:
        ratio = sample_time / dt
        if sample_time <= 0 or abs(ratio - round(ratio)) > 1e-9:
            raise InvalidInput(f"sample_time must be a positive multiple of dt={dt}, got {sample_time}")
        hold_steps = int(round(ratio))
    else:
        hold_steps = 0
    steps = int(math.ceil(t_final / dt - 1e-9))
    times = np.arange(steps + 1) * dt
    schedule: list[int] = []
    method = settings.method
    if method == "auto":
        schedule.append(_substeps(loop, 0.0, loop.z0, loop.command(loop.z0, 0.0) if hold_steps else None, dt,
                                  settings.cadence(dt)[1], settings))
        method = "lsoda" if not hold_steps and schedule[0] > settings.stiff_substeps else "rk4"
    if method == "lsoda" and hold_steps:
        raise InvalidInput("IntegrationSettings.method 'lsoda' is for continuous laws; a ZOH law (sample_time) "
                         "is integrated with RK4 between its samples")
    bar = progress_bar(steps * 3, progress, unit="step", desc=f"closed loop ({law.name})")
    checks: list[dict[str, Any]] = []
    converged = False

    def with_lsoda():
        rt = settings.lsoda_rtol
        runs = [_fly_lsoda(loop, times, rt, settings, 1, bar)]
        checks, ok = [], False
        for level in range(1, settings.max_refinements + 1):
            runs.append(_fly_lsoda(loop, times, rt * 10.0**-level, settings, 2**level, bar))
            ok, worst, why = _agreement(loop, runs[-2], runs[-1], settings.rtol, dt)
            checks.append({"lsoda_rtol": rt * 10.0**-level, "agree": ok,
                           "difference": worst if math.isfinite(worst) else None, "why": why})
            if ok:
                break
        described = (f"LSODA (scipy), law inside the right-hand side, rtol {rt:g} (RK4 substeps where it "
                     f"chatters: {runs[-1]['rk4_intervals']} output intervals); check: re-run at a tenth of the "
                     f"tolerance and half the RK4 steps (rtol {settings.rtol} of the tracking error)")
        return runs, checks, ok, described

    if method == "rk4":
        runs = [_fly(loop, times, hold_steps, settings, 1, schedule, bar)]
        for level in range(1, settings.max_refinements + 1):
            runs.append(_fly(loop, times, hold_steps, settings, 2**level, schedule, bar))
            ok, worst, why = _agreement(loop, runs[-2], runs[-1], settings.rtol, dt)
            checks.append({"refine": 2**level, "agree": ok, "difference": worst if math.isfinite(worst) else None,
                           "why": why})
            if ok:
                converged = True
                break
        described = (f"rk4, substeps from the closed loop's spectral radius (safety {settings.safety}), "
                     f"step-halving check (rtol {settings.rtol})")
        if not converged and settings.method == "auto" and not hold_steps:
            # RK4 was the automatic choice and its halvings never agreed (a loop riding its limits
            # through noise): LSODA with its own check decides, and the record keeps RK4's checks
            rk4_checks = checks
            runs, checks, converged, described = with_lsoda()
            described += f"; after RK4 did not converge in {len(rk4_checks)} halvings"
            checks = [{**c, "method": "rk4"} for c in rk4_checks] + checks
    else:
        runs, checks, converged, described = with_lsoda()
    if bar is not None:
        bar.close()
    fine = runs[-1]
    if not converged:
        status = RunStatus.NOT_CONVERGED
        n_rk4 = sum(c.get("method") == "rk4" for c in checks)
        tried = (f"{n_rk4} RK4 and {len(checks) - n_rk4} LSODA refinement(s)" if n_rk4
                 else f"{len(checks)} refinement(s)")
        message = (f"not converged: with {tried} the answer still changes "
                   f"({checks[-1]['why']}); finest run: {fine['message'] or 'completed'}")
    elif fine["how"] == "completed":
        status, message = RunStatus.FLOWN, ""
    elif fine["how"] == "left envelope":
        status, message = RunStatus.LEFT_ENVELOPE, fine["message"]
    elif fine["how"] == "ended":
        status, message = RunStatus.ENDED, fine["message"]
    else:
        status, message = RunStatus.NUMERICALLY_UNSTABLE, f"numerically unstable: {fine['message']}"
    n, m, nm = loop.n, loop.m, loop.nm
    Zs, Rs = fine["Z"], fine["R"]
    X, Xm = Zs[:, :n], Zs[:, n + m:n + m + nm]
    Y = X[:, loop.yi]
    Ym = Xm @ loop.Cm.T + Rs @ loop.Dm.T
    beta = np.array(fine["B"]) if fine["B"] and fine["B"][0].size else None
    pp = np.array(fine["P"]) if fine["P"] and fine["P"][0].size else None
    kd = fine["k_done"]
    integ = {"method": described,
             "output_interval_s": dt, "step_min_s": fine["h_min"], "step_max_s": fine["h_max"],
             "refinements": len(checks), "converged": converged, "checks": checks}
    return ClosedLoopResult(
        law=law.name, t=times[:kd + 1], x=X, u_command=fine["U_cmd"], u=fine["U"], x_m=Xm, y=Y, y_m=Ym,
        e_i=Zs[:, n + m + nm:], r=Rs, beta=beta, p=pp, outside=fine["OUT"], saturated=fine["SAT"],
        frozen=fine["FRZ"], state_names=tuple(plant.state_names), input_names=tuple(plant.input_names),
        output_names=tuple(outputs), y0=loop.y0, u_trim=np.asarray(trim.u, float), limits=(loop.lo, loop.hi),
        completed=status in (RunStatus.FLOWN, RunStatus.ENDED), message=message, status=status, integration=integ,
        state_units=_units(getattr(plant, "state_layout", None), plant.state_names),
        input_units=_units(getattr(plant, "input_layout", None), plant.input_names),
        info={"dt": dt, "sample_time": sample_time, "anti_windup": loop.anti_windup,
              "tracking_time_s": loop.tracking_time_s, "wind": wind is not None,
              "premise_names": list(law.premise_names)},
    )
