"""The convergence check every closed-loop entry point uses: step halving, run by run.

A run is first flown at the stepper's level 0, then again with every step
halved (or, for LSODA, the tolerance divided by ten); it is reported when the
two agree — the tracked outputs within ``rtol`` of the peak tracking error
(with a floor of 1e-3 of the commanded change and 1e-6 absolute), the same
outcome, and, for a run that stopped or ended, the same stop time within two
output intervals.  Otherwise it is refined again, up to ``max_refinements``
times, together with the other runs still undecided (a smaller batch); a run
that never agrees is reported as not converged (no verdict).  This is what
makes a verdict about a design trustworthy: it is never an integrator's
artefact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .passes import PassResult, fly_pass

__all__ = ["Decided", "agreement", "converge"]


def agreement(loop, i: int, coarse: dict[str, Any], fine: dict[str, Any], rtol: float,
              dt: float) -> tuple[bool, float, str]:
    """Whether run i's two integrations tell the same story (:meth:`PassResult.run` of each);
    (agree, worst relative difference, why not)."""
    if coarse["how"] != fine["how"]:
        return False, math.inf, f"the outcome changed ({coarse['how']} -> {fine['how']})"
    if coarse["how"] != "completed" and abs(coarse["k_done"] - fine["k_done"]) > 2:
        return False, math.inf, (f"the stop time moved by {abs(coarse['k_done'] - fine['k_done']) * dt:.3g} s")
    kk = min(coarse["k_done"], fine["k_done"]) + 1
    n, m, nm = loop.n, loop.m, loop.nm
    y0 = loop.y0[i]
    yc, yf = coarse["Z"][:kk, :n][:, loop.yi], fine["Z"][:kk, :n][:, loop.yi]
    ymf = fine["Z"][:kk, n + m:n + m + nm] @ loop.Cm.T + fine["R"][:kk] @ loop.Dm.T
    peak = np.max(np.abs(yf - ymf), axis=0)
    change = np.max(np.abs(fine["R"][:kk] - y0), axis=0)
    scale = np.maximum(np.maximum(peak, 1e-3 * change), 1e-6 * (1.0 + np.abs(y0)))
    worst = float(np.max(np.max(np.abs(yc - yf), axis=0) / scale))
    return worst <= rtol, worst, "" if worst <= rtol else f"outputs differ by {worst:.3g} of the tracking error"


@dataclass
class Decided:
    """A run's finest pass (``result`` row ``row``), whether it converged, and the check's record."""

    result: PassResult
    row: int
    converged: bool
    checks: list[dict[str, Any]]


def converge(loop, stepper_cls, settings, dt: float, steps: np.ndarray, *, hold_steps: int = 0,
             record_schedule: bool = False, schedule: np.ndarray | None = None, on_interval=None) -> list[Decided]:
    """Fly every run of ``loop`` by ``stepper_cls`` until its halvings agree (module docstring);
    one :class:`Decided` per run, in order.  ``schedule`` (runs, intervals): steps per interval
    already chosen (0 elsewhere), shared by the passes."""
    R = loop.runs
    if schedule is None:
        schedule = np.zeros((R, max(int(steps.max()), 1)), dtype=int)
    kw = dict(hold_steps=hold_steps, record_schedule=record_schedule, on_interval=on_interval)
    paired = None
    if R > 1 and on_interval is None and stepper_cls.pairs_levels(loop, hold_steps):
        # levels 0 and 1 in one pass over the runs twice (Stepper.level_pair): the same two records
        both = fly_pass(loop.take(np.concatenate([np.arange(R), np.arange(R)])),
                        stepper_cls.level_pair(settings, schedule), dt, np.concatenate([steps, steps]), **kw)
        prev, paired = both.take(slice(0, R)), both.take(slice(R, 2 * R))
    else:
        prev = fly_pass(loop, stepper_cls(settings, 0, schedule), dt, steps, **kw)
    decided: list[Decided | None] = [None] * R
    checks: list[list[dict[str, Any]]] = [[] for _ in range(R)]
    todo, sub_loop = np.arange(R), loop
    for level in range(1, settings.max_refinements + 1):
        sched = schedule[todo]
        stepper = stepper_cls(settings, level, sched)
        if level == 1 and paired is not None:
            fine = paired  # (its intervals first reached at level 1 chose their steps in the shared schedule)
        else:
            fine = fly_pass(sub_loop, stepper, dt, steps[todo], **kw)
            schedule[todo] = sched  # intervals first reached at this level keep their steps
        keep = []
        for j, i in enumerate(todo):
            ok, worst, why = agreement(sub_loop, j, prev.run(j), fine.run(j), settings.rtol, dt)
            checks[i].append({**stepper.check_entry(), "agree": ok,
                              "difference": worst if math.isfinite(worst) else None, "why": why})
            if ok or level == settings.max_refinements:
                decided[i] = Decided(fine, j, ok, checks[i])
            else:
                keep.append(j)
        if not keep:
            break
        sel = np.array(keep)
        todo, sub_loop, prev = todo[sel], sub_loop.take(sel), fine.take(sel)
    return [d for d in decided if d is not None]
