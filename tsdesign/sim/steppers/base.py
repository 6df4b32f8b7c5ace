"""The stepper contract: how a method advances a closed loop over one output interval.

A closed-loop run is integrated output interval by output interval
(:func:`tsdesign.sim.passes.fly_pass`: records, ends, dropped rows); at each
interval the pass hands the stepper the loop (:class:`~tsdesign.sim.loop.ClosedLoop`),
the rows still flying and the loop's evaluation at the interval's start, and
the stepper returns the states at its end, with the rows it stopped and why.
A stepper is made for one refinement level of the convergence check
(:mod:`tsdesign.sim.convergence`): level 0 is the first pass, level k the k-th
halving (``refine`` = 2^k).  The explicit one-step maps (``step``) also serve
open-loop :func:`~tsdesign.sim.simulate.simulate`.

Adding a method is one file with a :class:`Stepper` subclass and one line in
the registry (``tsdesign/sim/steppers/__init__.py``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from ..jacobian import spectral_radius

__all__ = ["AIRLESS", "ExplicitStepper", "Stages", "Stepper", "Stop", "substeps_for"]

Stop = tuple[int, str, str]  # (row, how, message): a run the stepper stopped in this interval
AIRLESS = "no airspeed (the aircraft model is not defined there)"  # a compiled loop's rows without a plant


class Stages:
    """ż of the loop at the stages of one output interval (``stages(t, z)``), noting the rows whose
    plant could not be evaluated (``left``: row -> message, the first one per row)."""

    def __init__(self, loop, held=None):
        self.loop, self.held, self.left = loop, held, {}
        self.go: np.ndarray | None = None  # the rows this substep advances (only their failures count)

    def __call__(self, t: np.ndarray, z: np.ndarray) -> np.ndarray:
        ev = self.loop.evaluate(t, z, held=self.held)
        if ev.left is not None:
            self._note(ev.left)
        return ev.zdot

    def _note(self, left: list[str | None]) -> None:
        for i, why in enumerate(left):
            if why is not None and (self.go is None or self.go[i]):
                self.left.setdefault(i, why)

    def evaluate(self, t: np.ndarray, z: np.ndarray):
        ev = self.loop.evaluate(t, z, held=self.held)
        if ev.left is not None:  # (rare: a plant that could not be evaluated)
            self._note(ev.left)
        return ev

    def stops(self, stepper: Stepper, k: int, active: np.ndarray, steps: np.ndarray, g: np.ndarray) -> list[Stop]:
        """The active rows that left their plant's envelope in interval k."""
        return [(i, "left envelope", f"stopped at t = {stepper.stop_time(k, int(steps[g[i]])):.3f} s: {why}")
                for i, why in sorted(self.left.items()) if active[i]]


class Stepper(ABC):
    """One integration method of the closed loop (module docstring).

    Parameters
    ----------
    settings : IntegrationSettings
    level : the refinement level of the convergence check (0: the first pass)
    schedule : (runs, intervals) int, shared by the passes of one check: the steps per output
        interval chosen for each run (0 where not chosen yet); the refined passes reuse them
    """

    name: ClassVar[str]
    order: ClassVar[int]
    one_run_only: ClassVar[bool] = False      # LSODA: scipy's solver integrates one state vector
    sampled_laws: ClassVar[bool] = True       # whether it integrates a sampled (zero-order-hold) law
    check_key: ClassVar[str] = "refine"

    def __init__(self, settings, level: int, schedule: np.ndarray):
        self.settings, self.level, self.schedule = settings, level, schedule
        self.refine = 2**level

    def start(self, loop, dt: float, steps: np.ndarray) -> None:
        """Before the first interval of a pass over runs with ``steps`` output intervals each."""
        self.dt, self.steps = dt, steps
        self.every, self.h_cap = self.settings.cadence(dt)

    def take(self, keep: np.ndarray) -> None:  # noqa: B027 - a stepper without per-run state keeps none
        """The pass dropped every row but ``keep``: the stepper's per-row state follows."""

    @abstractmethod
    def advance(self, loop, k: int, t: np.ndarray, z: np.ndarray, ev, active: np.ndarray, g: np.ndarray,
                held) -> tuple[np.ndarray, list[Stop]]:
        """The states (R, n_z) at the end of output interval k of the rows ``active`` (the others
        returned as they are) and the rows stopped in it.  ``t`` (R,) = k·dt, ``ev`` the loop's
        :class:`~tsdesign.sim.loop.Evaluation` at (t, z), ``g`` each row's run (the rows of
        ``schedule``), ``held`` a sampled law's (u_cmd, schedule) or None."""

    def stop_time(self, k: int, steps: int) -> float:
        """The time a stop in interval k is reported at (its start)."""
        return k * self.dt

    def check_entry(self) -> dict[str, Any]:
        """What this level changes, for the convergence check's record."""
        return {self.check_key: self.refine}

    def step_range(self, k_done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each run's smallest and largest step (s) over its intervals up to ``k_done``."""
        used = [self.schedule[i, :max(int(k_done[i]), 1)] for i in range(k_done.size)]
        return (np.array([self.dt / (self.refine * u.max()) for u in used]),
                np.array([self.dt / (self.refine * u.min()) for u in used]))

    def extra(self) -> dict[str, Any]:
        """Anything more the pass records (per method)."""
        return {}

    # -- shared by the methods with steps per interval ------------------------------------------

    def choose_steps(self, loop, k: int, t: np.ndarray, z: np.ndarray, active: np.ndarray, g: np.ndarray,
                     held) -> None:
        """Fill ``schedule[g, k]`` for the active rows that have none yet (:meth:`steps_at`)."""
        need = active & (self.schedule[g, k] == 0)
        if need.any():
            self.schedule[g[need], k] = self.steps_at(loop, k, t, z, need, g, held)

    def steps_at(self, loop, k: int, t: np.ndarray, z: np.ndarray, need: np.ndarray, g: np.ndarray,
                 held) -> np.ndarray:
        """The steps per output interval of the rows ``need`` at interval k (default: the stiffness
        rule of :func:`substeps_for`, re-evaluated every ``jacobian_interval_s``)."""
        if k % self.every == 0 or k == 0:
            rho = spectral_radius(loop, t, z, held)
            return np.array([substeps_for(float(rho[i]), self.dt, self.h_cap, self.settings, self.stability)
                             for i in np.flatnonzero(need)], dtype=int)
        return self.schedule[g[need], k - 1]

    def too_stiff(self, k: int, sub: np.ndarray, active: np.ndarray) -> list[Stop]:
        """The active rows whose steps per interval exceed ``max_substeps``."""
        s = self.settings
        if not (sub > s.max_substeps).any():
            return []
        return [(int(i), "too stiff", f"stopped at t = {k * self.dt:.3f} s: the loop needs {sub[i]} substeps per "
                 f"{self.dt:g} s (more than {s.max_substeps})")
                for i in np.flatnonzero(active & (sub > s.max_substeps))]

    stability: ClassVar[float] = math.inf


def substeps_for(rho: float, dt: float, h_cap: float, settings, stability: float) -> int:
    """Substeps k per output interval dt with dt/k ≤ min(h_cap, safety·stability/ρ) for a loop of
    spectral radius ρ (``stability``: the method's real-axis stability bound |hλ|); a non-finite
    ρ (a non-finite Jacobian) gives ``max_substeps + 1``, which stops the run as too stiff."""
    if not math.isfinite(rho):
        return settings.max_substeps + 1
    h_max = min(h_cap, settings.safety * stability / rho) if rho > 0 else h_cap
    return max(1, math.ceil(dt / h_max - 1e-9))


class ExplicitStepper(Stepper):
    """An explicit Runge–Kutta method in the closed loop: each run splits every output interval
    into its own k_i substeps, h_i = dt/k_i ≤ ``safety``·(the method's real-axis stability
    bound)/ρ_i, ρ_i the spectral radius of its own finite-difference Jacobian (position limits
    removed) evaluated every ``jacobian_interval_s``; the batch takes max_i k_i substeps and a
    run is advanced only on its first k_i of them (masked), so a run's arithmetic is its own.
    The law is evaluated at every stage (continuous) or held (a sampled law)."""

    step: ClassVar[Callable[..., np.ndarray]]  # the one-step map (f, t, x, h, k1=None, hx=None)
    fused: ClassVar[str | None] = None  # the name a loop's compiled substeps know this method by (loop.fused_substeps)

    def advance(self, loop, k, t, z, ev, active, g, held):
        if g.size == 1:
            return self._advance_one(loop, k, t, z, ev, g, held)
        self.choose_steps(loop, k, t, z, active, g, held)
        sub = self.refine * self.schedule[g, k]
        stops = self.too_stiff(k, sub, active)
        active = active.copy()
        for i, _, _ in stops:
            active[i] = False
        h = self.dt / np.maximum(sub, 1)
        f = Stages(loop, held)
        fuse = getattr(loop, "fused_substeps", None) if held is None and self.fused is not None else None
        done = fuse(self.fused, k * self.dt, h, z, sub, active, ev.zdot) if fuse is not None else None
        if done is not None:  # the loop's compiled substeps: the same arithmetic in one call (no Python per stage)
            z, left = done
            for i in left:
                f.left.setdefault(i, AIRLESS)
            return z, stops + f.stops(self, k, active, self.steps, g)
        hh = h[:, None]
        step = type(self).step
        for q in range(int(sub[active].max()) if active.any() else 0):
            go = f.go = active & (q < sub)
            tq = k * self.dt + q * h
            new = step(f, tq, z, h, k1=ev.zdot if q == 0 else None, hx=hh)
            z = new if go.all() else np.where(go[:, None], new, z)
        return z, stops + f.stops(self, k, active, self.steps, g)

    def _advance_one(self, loop, k, t, z, ev, g, held):
        """:meth:`advance` of one run (an active one) in plain numbers: the same steps, the same
        arithmetic (h = dt/k_i as numpy computes it, the stage times k·dt + q·h), less overhead."""
        run = int(g[0])
        if self.schedule[run, k] == 0:
            self.schedule[run, k] = self.steps_at(loop, k, t, z, np.ones(1, dtype=bool), g, held)[0]
        sub = self.refine * int(self.schedule[run, k])
        if sub > self.settings.max_substeps:
            return z, self.too_stiff(k, np.array([sub]), np.ones(1, dtype=bool))
        h = self.dt / sub
        f = Stages(loop, held)
        step = type(self).step
        for q in range(sub):
            z = step(f, np.array([k * self.dt + q * h]), z, h, k1=ev.zdot if q == 0 else None)
        return z, f.stops(self, k, np.ones(1, dtype=bool), self.steps, g)
