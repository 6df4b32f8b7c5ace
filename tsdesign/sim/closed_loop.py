"""Flying a closed loop: one run (:func:`closed_loop`) or many (:func:`closed_loop_batch`).

Both integrate the one set of loop equations (:class:`~tsdesign.sim.loop.ClosedLoop`,
its module docstring: [C] eq. (14) with actuators, anti-windup, sensors, the
reference model and the output-error integrals) by a stepper of the registry
(:mod:`tsdesign.sim.steppers`) under one convergence check
(:mod:`tsdesign.sim.convergence`): every run is flown again with its steps
halved and reported only when the two agree, so a verdict about a design is
never an integrator's artefact.  A single run is a batch of one.

Methods (``IntegrationSettings.method``, or ``method`` for a batch):

* ``"rk4"`` (and ``"ode1"``–``"ode3"``): each output interval ``dt`` is split into
  k substeps with h = dt/k ≤ ``safety``·(the method's real-axis stability bound)/ρ,
  ρ the spectral radius of the finite-difference Jacobian of the whole loop
  (plant, actuators, law with its position limits removed, reference model,
  integrators), re-evaluated every ``jacobian_interval_s`` — so a loop with
  1000 rad/s poles is integrated stably at any ``dt``;
* ``"ros2"``: the Rosenbrock W-method for stiff loops (:mod:`.steppers.ros2`),
  ``ceil(dt / max_step_s)`` steps per interval;
* ``"lsoda"`` (one run): scipy's LSODA with the continuous law inside the
  right-hand side, RK4 where it chatters on a limit (:mod:`.steppers.lsoda`);
* ``"auto"`` (one run; the default): RK4, or LSODA for a continuous law whose
  loop needs more than ``stiff_substeps`` RK4 substeps per output interval at
  the start; when RK4 was the automatic choice and its halvings never agree,
  the run is flown again by LSODA with its own check, and a run that never
  agrees either way is reported as not converged.

The law is evaluated at every stage (continuous) or at the sample instants
(zero-order hold, ``sample_time``).  Validity monitoring: the premises p(x)
are recorded with a flag where they leave the TS model's box (the weights are
then held at the box edge, TPtool's rule), and the weights β(t), so that |β̇|
can be compared with the φ of a T1-phi/nonPDC-phi certificate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..aircraft.base import NonlinearModel, Trim
from ..errors import InvalidInput
from ..progress import progress_bar
from ..status import RunStatus
from .blocks import EndOfRun, StateFunction, TimeFunction, Wind
from .closed_loop_result import ClosedLoopResult
from .convergence import Decided, converge
from .loop import ANTI_WINDUP, ClosedLoop
from .references import StateReference
from .steppers import STEPPERS, stepper
from .steppers.base import substeps_for
from .steppers.rk4 import RK4_REAL_STABILITY

__all__ = ["ANTI_WINDUP", "BATCH_METHODS", "IntegrationSettings", "closed_loop", "closed_loop_batch"]

# the methods a batch of runs is integrated by (LSODA integrates one state vector)
BATCH_METHODS = tuple(name for name, cls in STEPPERS.items() if not cls.one_run_only)


@dataclass(frozen=True)
class IntegrationSettings:
    """How the closed loop chooses and checks its integration steps (module docstring).

    safety : h·ρ ≤ safety·(the method's real-axis stability bound; 2.785 for RK4)
    jacobian_interval_s : how often ρ (and ROS2's W-matrix) is re-evaluated (s)
    max_step_s : an upper bound on h (s); None: the output interval
    rtol : agreement of the halved-step run, relative to each output's peak
        tracking error (with a floor of 1e-3 of its commanded change and 1e-6 absolute)
    max_refinements : halvings tried before a run is called not converged
    max_substeps : substeps per output interval beyond which the run is refused as too stiff
    method : "auto" (RK4, or LSODA for a continuous law whose loop needs more than
        ``stiff_substeps`` RK4 substeps per output interval at the start), or a method of
        :data:`tsdesign.sim.steppers.STEPPERS` ("rk4", "lsoda", ...)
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
        if self.method != "auto" and self.method not in STEPPERS:
            raise InvalidInput(f"IntegrationSettings.method must be 'auto' or one of {sorted(STEPPERS)}, "
                               f"got {self.method!r}")
        if self.max_refinements < 1:
            raise InvalidInput(f"IntegrationSettings.max_refinements must be >= 1, got {self.max_refinements}")


def _units(layout, names) -> tuple[str, ...]:
    return tuple(layout.unit(n) for n in names) if layout is not None else ("",) * len(names)


def _status(how: str, message: str, converged: bool, checks: list[dict[str, Any]]) -> tuple[RunStatus, str]:
    """The run's status and message from its finest pass and its check."""
    if not converged:
        n_rk4 = sum(c.get("method") == "rk4" for c in checks)
        tried = (f"{n_rk4} RK4 and {len(checks) - n_rk4} LSODA refinement(s)" if n_rk4
                 else f"{len(checks)} refinement(s)")
        return RunStatus.NOT_CONVERGED, (f"not converged: with {tried} the answer still changes "
                                         f"({checks[-1]['why']}); finest run: {message or 'completed'}")
    if how == "completed":
        return RunStatus.FLOWN, ""
    if how == "ended":
        return RunStatus.ENDED, message
    if how == "left envelope":
        return RunStatus.LEFT_ENVELOPE, message
    if how == "unresolved":
        return RunStatus.NOT_CONVERGED, f"not converged: {message}"
    return RunStatus.NUMERICALLY_UNSTABLE, f"numerically unstable: {message}"


def _result(loop: ClosedLoop, i: int, d: Decided, dt: float, integration: dict[str, Any], info: dict[str, Any]
            ) -> ClosedLoopResult:
    """Run i of ``loop`` from its decided pass."""
    res, j = d.result, d.row
    status, message = _status(res.how[j], res.message[j], d.converged, d.checks)
    kd = int(res.k_done[j])
    sl = slice(0, kd + 1)
    n, m, nm = loop.n, loop.m, loop.nm
    Z, Rs = res.Z[j, sl], res.R[j, sl]
    X, Xm = Z[:, :n], Z[:, n + m:n + m + nm]
    plant = loop.plant
    B = None if res.B is None or not res.B.shape[2] else res.B[j, sl]
    P = None if res.P is None or not res.P.shape[2] else res.P[j, sl]
    integ = {"method": integration["method"], "output_interval_s": dt, "step_min_s": float(res.h_min[j]),
             "step_max_s": float(res.h_max[j]), "refinements": len(d.checks), "converged": d.converged,
             "checks": d.checks, "rhs": integration["rhs"]}
    return ClosedLoopResult(
        law=loop.law.name, t=np.arange(kd + 1) * dt, x=X, u_command=res.U_cmd[j, sl], u=res.U[j, sl], x_m=Xm,
        y=X[:, loop.yi], y_m=Xm @ loop.Cm.T + Rs @ loop.Dm.T, e_i=Z[:, n + m + nm:n + m + nm + loop.ny], r=Rs,
        beta=B, p=P,
        outside=res.OUT[j, sl], saturated=res.SAT[j, sl], frozen=res.FRZ[j, sl],
        state_names=tuple(plant.state_names), input_names=tuple(plant.input_names), output_names=loop.outputs,
        y0=loop.y0[i], u_trim=loop.u_trim[i], limits=(loop.lo[i], loop.hi[i]),
        completed=status in (RunStatus.FLOWN, RunStatus.ENDED), message=message, status=status, integration=integ,
        state_units=_units(plant.state_layout, plant.state_names),
        input_units=_units(plant.input_layout, plant.input_names), info=info)


def _hold_steps(sample_time: float | None, dt: float) -> int:
    if sample_time is None:
        return 0
    ratio = sample_time / dt
    if sample_time <= 0 or abs(ratio - round(ratio)) > 1e-9:
        raise InvalidInput(f"sample_time must be a positive multiple of dt={dt}, got {sample_time}")
    return int(round(ratio))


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
    anti_windup: bool | str = "back-calculation",
    tracking_time_s: float = 1.0,
    wind: Callable[[float], np.ndarray] | None = None,
    progress: bool | None = None,
    integration: IntegrationSettings | None = None,
    end: Callable[[float, np.ndarray], str | None] | None = None,
    sensor: Callable[[float, np.ndarray], np.ndarray] | None = None,
    evaluation: Callable[[ClosedLoop], ClosedLoop] | None = None,
    estimator=None,
) -> ClosedLoopResult:
    """Fly the nonlinear plant under a scheduled model-reference law (one run).

    Parameters
    ----------
    plant : NonlinearModel, or a plant block (:class:`~tsdesign.sim.blocks.PlantRows`)
        With ``actuators`` (position limits relative to trim where the model
        says so).
    law : ScheduledLaw (PDCLaw, GainScheduledLaw, ...)
    reference_model : ReferenceModel
    outputs : state names of the tracked outputs y (the reference model's order)
    trim : Trim
        The initial condition (x, u); y0 = x_m0 = y(trim).
    reference : callable t -> r (e.g. :class:`~tsdesign.sim.references.RampSequence`), a
        :class:`~tsdesign.sim.references.StateReference` r(t, x) (guidance: the reference
        depends on where the aircraft is), or a rows block r(t (R,), X (R, n)) with ``take``
        (e.g. :class:`~tsdesign.landing.guidance.RunwayPath`)
    t_final : float
        Duration (s).
    dt : float
        The output interval (s): the recorded time grid.  The integration
        steps are chosen inside it (module docstring), never larger.
    sample_time : float, optional
        Zero-order-hold controller at this period (a multiple of ``dt``);
        None evaluates the law continuously (at every stage).
    anti_windup : {"clamp", "back-calculation", "none"} or bool
        ``"back-calculation"`` (default, chosen by measurement on the F-16 manoeuvres: continuous,
        so the integration converges, and it flies T1-Q across the box where clamping does not);
        ``"clamp"`` (True): conditional integration per channel; ``"none"`` (False)
        (:mod:`tsdesign.sim.loop`).
    tracking_time_s : float
        T_t of the back-calculation.
    wind : callable t -> wind vector, or a :class:`~tsdesign.sim.blocks.Wind`, optional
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
        integrals see it (e.g. :class:`~tsdesign.landing.ils.ILSReceiver`); the
        plant flies its true state, and the result records the true state.
    evaluation : callable (ClosedLoop) -> ClosedLoop, optional
        Replaces the loop built from the blocks by one that evaluates the same equations
        otherwise (e.g. :func:`tsdesign.landing.compiled.landing_loop`, compiled); the
        record's ``rhs`` says which one flew.
    estimator : :class:`~tsdesign.sim.estimator.Estimator`, optional
        The law feeds back the observer's estimate of the TS states instead of the states
        (docs/observer.md); the estimate is recorded in ``info["x_hat"]`` (names in
        ``info["estimated_states"]``: the states not measured).

    Returns
    -------
    ClosedLoopResult
        ``status`` is one of :class:`~tsdesign.status.RunStatus`; ``integration``
        records the method, the step range, the refinements and the check's result.
    """
    settings = integration or IntegrationSettings()
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidInput(f"dt (the output interval) must be a positive number of seconds, got {dt}")
    if not (t_final > 0 and math.isfinite(t_final)):
        raise InvalidInput(f"t_final must be a positive number of seconds, got {t_final}")
    hold_steps = _hold_steps(sample_time, dt)
    if isinstance(reference, StateReference):
        ref_block = reference if hasattr(reference, "take") else StateFunction(reference)
    elif hasattr(reference, "take"):
        ref_block = reference
    else:
        ref_block = TimeFunction(reference)
    wind_block = None if wind is None else (wind if isinstance(wind, Wind) else Wind(TimeFunction(wind)))
    loop = ClosedLoop(plant, law, reference_model, outputs, trim.x, trim.u, ref_block, wind=wind_block,
                      sensor=sensor, anti_windup=anti_windup, tracking_time_s=tracking_time_s,
                      end=None if end is None else EndOfRun(end), single_run=True, estimator=estimator)
    if evaluation is not None:
        loop = evaluation(loop)
    steps = int(math.ceil(t_final / dt - 1e-9))
    method = settings.method
    schedule = np.zeros((1, max(steps, 1)), dtype=int)
    if method == "auto":
        t0 = np.zeros(1)
        held = None
        if hold_steps:
            u0, s0, _ = loop.command(t0, loop.z0)
            held = (u0, s0)
        from .jacobian import spectral_radius

        schedule[0, 0] = substeps_for(float(spectral_radius(loop, t0, loop.z0, held)[0]), dt,
                                      settings.cadence(dt)[1], settings, RK4_REAL_STABILITY)
        method = "lsoda" if not hold_steps and schedule[0, 0] > settings.stiff_substeps else "rk4"
    cls = stepper(method)
    if hold_steps and not cls.sampled_laws:
        raise InvalidInput(f"IntegrationSettings.method {method!r} is for continuous laws; a ZOH law (sample_time) "
                           "is integrated with an explicit method between its samples")
    bar = progress_bar(steps * 3, progress, unit="step", desc=f"closed loop ({law.name})")
    tick = None if bar is None else (lambda: bar.update(1))
    kw = dict(hold_steps=hold_steps, record_schedule=True, on_interval=tick)
    arr = np.array([steps])
    if cls.one_run_only:
        d = converge(loop, cls, settings, dt, arr, schedule=schedule, **kw)[0]
        described = _lsoda_described(settings, d)
    else:
        d = converge(loop, cls, settings, dt, arr, schedule=schedule, **kw)[0]
        described = (f"{method}, substeps from the closed loop's spectral radius (safety {settings.safety}), "
                     f"step-halving check (rtol {settings.rtol})") if method != "ros2" else _batch_described(
            settings, method)
        if not d.converged and settings.method == "auto" and not hold_steps:
            # RK4 was the automatic choice and its halvings never agreed (a loop riding its limits
            # through noise): LSODA with its own check decides, and the record keeps RK4's checks
            rk4_checks = d.checks
            d = converge(loop, stepper("lsoda"), settings, dt, arr, **kw)[0]
            described = _lsoda_described(settings, d) + f"; after RK4 did not converge in {len(rk4_checks)} halvings"
            d.checks = [{**c, "method": "rk4"} for c in rk4_checks] + d.checks
    if bar is not None:
        bar.close()
    info = {"dt": dt, "sample_time": sample_time, "anti_windup": loop.anti_windup,
            "tracking_time_s": loop.tt, "wind": wind is not None, "premise_names": list(law.premise_names)}
    if estimator is not None:
        off = loop.n + loop.m + loop.nm + loop.ny
        kd = int(d.result.k_done[d.row])
        info["x_hat"] = d.result.Z[d.row, :kd + 1, off:off + loop.ne]
        info["estimated_states"] = list(estimator.estimated)
        info["estimate_names"] = list(estimator.state_names)
    return _result(loop, 0, d, dt, {"method": described, "rhs": loop.describe_rhs()}, info)


def _lsoda_described(settings: IntegrationSettings, d: Decided) -> str:
    rt = settings.lsoda_rtol
    return (f"LSODA (scipy), law inside the right-hand side, rtol {rt:g} (RK4 substeps where it "
            f"chatters: {d.result.extra.get('rk4_intervals', 0)} output intervals); check: re-run at a tenth of the "
            f"tolerance and half the RK4 steps (rtol {settings.rtol} of the tracking error)")


def _batch_described(settings: IntegrationSettings, method: str) -> str:
    steps = (f"substeps from each run's spectral radius (safety {settings.safety})" if method != "ros2" else
             f"W-matrix each run's Jacobian, renewed every {settings.jacobian_interval_s:g} s and where its "
             "actuators' limits change")
    return f"{method} (batched), {steps}, step-halving check (rtol {settings.rtol})"


def closed_loop_batch(loop: ClosedLoop, *, t_final_s, dt: float, integration: IntegrationSettings | None = None,
                      method: str = "rk4", record_schedule: bool = False) -> list[ClosedLoopResult]:
    """Fly every run of ``loop`` (R runs, each its own plant parameters, trim, offsets,
    references, winds and duration ``t_final_s`` (R,)) by ``method`` (one of
    :data:`BATCH_METHODS`); one :class:`ClosedLoopResult` per run, in order.  Each run's
    steps and check are its own, so a run's result does not depend on the batch (a test
    checks this exactly).  ``record_schedule``: also record each sample's premises and
    weights (off for campaigns: a 500-run batch of 16 rules would hold 0.25 GB more)."""
    settings = integration or IntegrationSettings()
    if method not in BATCH_METHODS:
        raise InvalidInput(f"closed_loop_batch: method must be one of {BATCH_METHODS}, got {method!r}")
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidInput(f"dt (the output interval) must be a positive number of seconds, got {dt}")
    if settings.method == "lsoda":
        raise InvalidInput("closed_loop_batch integrates a batch; LSODA integrates one run "
                           "(IntegrationSettings.method 'auto' or 'rk4')")
    tf = np.asarray(t_final_s, float)
    if tf.ndim == 0:
        tf = np.full(loop.runs, float(tf))
    if tf.shape != (loop.runs,):
        raise InvalidInput(f"t_final_s must have one value per run ({loop.runs} runs), got shape {tf.shape}")
    if not np.all(np.isfinite(tf) & (tf > 0)):
        raise InvalidInput(f"t_final_s must be positive numbers of seconds, got {tf}")
    steps = np.ceil(tf / dt - 1e-9).astype(int)
    decided = converge(loop, stepper(method), settings, dt, steps, record_schedule=record_schedule)
    integ = {"method": _batch_described(settings, method), "rhs": loop.describe_rhs()}
    info = {"dt": dt, "sample_time": None, "anti_windup": loop.anti_windup, "tracking_time_s": loop.tt,
            "wind": loop.wind is not None, "premise_names": list(loop.law.premise_names)}
    return [_result(loop, i, d, dt, integ, info) for i, d in enumerate(decided)]
