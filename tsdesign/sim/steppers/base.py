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

from ..jacobian import spectral_radius, take_held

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
        runs, refine = self.runs_of(np.arange(k_done.size))
        refine = np.broadcast_to(refine, k_done.shape)
        used = [self.schedule[runs[i], :max(int(k_done[i]), 1)] for i in range(k_done.size)]
        return (np.array([self.dt / (refine[i] * u.max()) for i, u in enumerate(used)]),
                np.array([self.dt / (refine[i] * u.min()) for i, u in enumerate(used)]))

    # -- two levels in one pass ------------------------------------------------------------------

    _subset: tuple | None = None  # (loop, rows, the loop of those rows) of the last Jacobians of a subset
    run_of: np.ndarray | None = None     # a level pair's: each record row's run (its row of ``schedule``)
    refine_of: np.ndarray | None = None  # a level pair's: each record row's refinement (1, then 2)

    @classmethod
    def pairs_levels(cls, loop, hold_steps: int) -> bool:
        """Whether levels 0 and 1 of the convergence check fly as one pass (:meth:`level_pair`)."""
        return False

    @classmethod
    def level_pair(cls, settings, schedule: np.ndarray) -> Stepper:
        """Levels 0 and 1 as one pass over every run twice: record row r is run r at level 0, row
        R + r run r at level 1 (R = ``schedule``'s runs), the two sharing the run's schedule as the
        two passes do (level 0 chooses an interval's steps; level 1 where level 0 never got there).
        Each row's arithmetic is its own, so the two halves are the two passes' records; the batch's
        per-interval work is paid once instead of twice."""
        st = cls(settings, 0, schedule)
        R = schedule.shape[0]
        st.run_of = np.concatenate([np.arange(R), np.arange(R)])
        st.refine_of = np.concatenate([np.ones(R, dtype=int), np.full(R, 2)])
        return st

    def runs_of(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray | int]:
        """(each record row's run, its refinement) of record rows ``g``."""
        if self.run_of is None:
            return g, self.refine
        return self.run_of[g], self.refine_of[g]

    def extra(self) -> dict[str, Any]:
        """Anything more the pass records (per method)."""
        return {}

    # -- shared by the methods with steps per interval ------------------------------------------

    def choose_steps(self, loop, k: int, t: np.ndarray, z: np.ndarray, active: np.ndarray, g: np.ndarray,
                     held) -> None:
        """Fill ``schedule[g, k]`` for the active rows that have none yet (:meth:`steps_at`); ``g``
        each row's run.  Where two rows share a run (a level pair) the first, level 0, chooses."""
        need = active & (self.schedule[g, k] == 0)
        if need.any():
            if self.run_of is not None:
                rows = np.flatnonzero(need)
                first = np.unique(g[rows], return_index=True)[1]
                need = np.zeros_like(need)
                need[rows[first]] = True
            self.schedule[g[need], k] = self.steps_at(loop, k, t, z, need, g, held)

    def steps_at(self, loop, k: int, t: np.ndarray, z: np.ndarray, need: np.ndarray, g: np.ndarray,
                 held) -> np.ndarray:
        """The steps per output interval of the rows ``need`` at interval k (default: the stiffness
        rule of :func:`substeps_for`, re-evaluated every ``jacobian_interval_s``)."""
        if k % self.every == 0 or k == 0:
            rows = np.flatnonzero(need)
            # a ρ at most safety·stability/h_cap gives h_cap's steps: above it the eigenvalues decide
            enough = self.settings.safety * self.stability / self.h_cap
            if rows.size <= SUBSET_FRACTION * need.size:  # the Jacobians of those rows only, by their own loop
                key = rows.tobytes()
                if self._subset is None or self._subset[0] is not loop or self._subset[1] != key:
                    self._subset = (loop, key, loop.take(rows))  # kept while the rows are the same (a pair's)
                rho = spectral_radius(self._subset[2], t[rows], z[rows], take_held(held, rows), enough=enough)
            else:
                rho = spectral_radius(loop, t, z, held, enough=enough)[rows]
            return np.array([substeps_for(float(r), self.dt, self.h_cap, self.settings, self.stability)
                             for r in rho], dtype=int)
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


SUBSET_FRACTION = 0.75  # at most this share of the rows needing ρ: their Jacobians alone (a level pair's half)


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

    @classmethod
    def pairs_levels(cls, loop, hold_steps: int) -> bool:
        """A continuous law on a loop whose compiled substeps fuse this method: the rows of the
        two levels then take their own substeps in one call (numpy's substeps would evaluate the
        level-0 rows at the level-1 rows' extra stages)."""
        fuses = getattr(loop, "fuses", None)
        return cls.fused is not None and hold_steps == 0 and fuses is not None and bool(fuses(cls.fused))

    def advance(self, loop, k, t, z, ev, active, g, held):
        runs, refine = self.runs_of(g)
        if g.size == 1:
            return self._advance_one(loop, k, t, z, ev, g, held)
        self.choose_steps(loop, k, t, z, active, runs, held)
        sub = refine * self.schedule[runs, k]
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
        runs, refine = self.runs_of(g)
        run = int(runs[0])
        if self.schedule[run, k] == 0:
            self.schedule[run, k] = self.steps_at(loop, k, t, z, np.ones(1, dtype=bool), runs, held)[0]
        sub = int(np.broadcast_to(refine, (1,))[0]) * int(self.schedule[run, k])
        if sub > self.settings.max_substeps:
            return z, self.too_stiff(k, np.array([sub]), np.ones(1, dtype=bool))
        h = self.dt / sub
        f = Stages(loop, held)
        one = np.ones(1, dtype=bool)
        fuse = getattr(loop, "fused_substeps", None) if held is None and self.fused is not None else None
        done = fuse(self.fused, k * self.dt, np.array([h]), z, np.array([sub]), one, ev.zdot) if fuse else None
        if done is not None:  # the loop's compiled substeps (the same arithmetic)
            z, left = done
            for i in left:
                f.left.setdefault(i, AIRLESS)
            return z, f.stops(self, k, one, self.steps, g)
        step = type(self).step
        for q in range(sub):
            z = step(f, np.array([k * self.dt + q * h]), z, h, k1=ev.zdot if q == 0 else None)
        return z, f.stops(self, k, one, self.steps, g)
