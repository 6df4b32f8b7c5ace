"""One pass of a closed loop over its output grid: the interval loop every method shares.

:func:`fly_pass` integrates the R runs of a :class:`~tsdesign.sim.loop.ClosedLoop`
output interval by output interval with one stepper (:mod:`.steppers`):
at each interval it evaluates the loop at its start (the law's command, the
references, and the first stage of the step), records the runs on the output
grid, hands the interval to the stepper and then judges each run: stopped by
the stepper (too stiff, unresolved), left its plant's envelope, turned
non-finite, or met its end condition (recorded at the end of the interval).
Runs end at their own number of intervals.  When the runs still flying are at
most :data:`COMPACT_FRACTION` of the rows, the others are dropped (each row's
arithmetic is its own, so this changes no number; a landing batch's runs end
over a spread of ~1.5-3 min, and at R = 250 the batch had spent a third of its
evaluations on runs already on the ground).

A sampled law (``hold_steps`` > 0) is evaluated every ``hold_steps`` output
intervals and held in between (zero-order hold): the sample period belongs to
the controller, the integration step to the solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .jacobian import take_held

__all__ = ["COMPACT_FRACTION", "PassResult", "fly_pass"]

COMPACT_FRACTION = 0.9


@dataclass
class PassResult:
    """Every run's records on its output grid (R, intervals + 1, ...) after one pass."""

    Z: np.ndarray
    U_cmd: np.ndarray
    U: np.ndarray
    SAT: np.ndarray
    R: np.ndarray
    OUT: np.ndarray
    FRZ: np.ndarray
    k_done: np.ndarray
    how: np.ndarray
    message: np.ndarray
    h_min: np.ndarray
    h_max: np.ndarray
    P: np.ndarray | None = None
    B: np.ndarray | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def take(self, sel: np.ndarray | slice) -> PassResult:
        """The records of runs ``sel`` (a slice: views of these records)."""
        def pick(a):
            return None if a is None else a[sel]

        return PassResult(self.Z[sel], self.U_cmd[sel], self.U[sel], self.SAT[sel], self.R[sel], self.OUT[sel],
                          self.FRZ[sel], self.k_done[sel], self.how[sel], self.message[sel], self.h_min[sel],
                          self.h_max[sel], pick(self.P), pick(self.B), dict(self.extra))

    def run(self, i: int) -> dict[str, Any]:
        """Run i's outcome and records up to its last sample (the convergence check compares these)."""
        return {"how": self.how[i], "k_done": int(self.k_done[i]), "Z": self.Z[i], "R": self.R[i]}


def fly_pass(loop, stepper, dt: float, steps: np.ndarray, *, hold_steps: int = 0, record_schedule: bool = False,
             on_interval=None) -> PassResult:
    """Integrate every run of ``loop`` over its own ``steps`` (R,) output intervals of ``dt``
    with ``stepper`` (module docstring); ``record_schedule``: also record each sample's
    premises and weights (P, B); ``on_interval``: called after each interval (a progress bar)."""
    R, nz = loop.z0.shape
    n, m = loop.n, loop.m
    kmax = int(steps.max())
    g = np.arange(R)  # the run (row of the outputs) of each row of the loop: compacted as runs end
    stepper.start(loop, dt, steps)
    Z = record_array((R, kmax + 1, nz))
    U_cmd = record_array((R, kmax + 1, m))
    U = record_array((R, kmax + 1, m))
    SAT = np.zeros((R, kmax + 1, m), dtype=bool)
    Rr = record_array((R, kmax + 1, loop.ny))
    OUT = np.zeros((R, kmax + 1), dtype=bool)
    FRZ = np.zeros((R, kmax + 1, loop.ny), dtype=bool)
    P = B = None
    z = loop.z0.copy()
    active = np.ones(R, dtype=bool)
    k_done = np.zeros(R, dtype=int)
    how = np.array(["completed"] * R, dtype=object)
    msg = np.array([""] * R, dtype=object)
    rows = np.arange(R)
    held = None
    steps_g = steps  # each row's intervals (steps[g], kept with the rows)

    def record(k: int, a: np.ndarray | slice, ev, z_now: np.ndarray, u_cmd: np.ndarray, schedule=None) -> None:
        """Sample k of the rows ``a`` (a slice: every row, each its own run, as before any run ended)."""
        nonlocal P, B
        ga = a if isinstance(a, slice) else g[a]
        Z[ga, k], U_cmd[ga, k], Rr[ga, k] = z_now[a], u_cmd[a], ev.r[a]
        lo, hi = loop.lo[a], loop.hi[a]
        U[ga, k] = ev.u[a] if ev.u is not None else loop.act.output(z_now[a, n:n + m], u_cmd[a], lo, hi)
        SAT[ga, k] = (u_cmd[a] > hi) | (u_cmd[a] < lo)
        src = ev if schedule is None else schedule
        if src.outside is not None:
            OUT[ga, k] = src.outside[a]
        if record_schedule:
            if P is None:
                P = np.zeros((R, kmax + 1, 0 if src.p is None else src.p.shape[1]))
                B = np.zeros((R, kmax + 1, 0 if src.beta is None else src.beta.shape[1]))
            if src.p is not None:
                P[ga, k] = src.p[a]
            if src.beta is not None:
                B[ga, k] = src.beta[a]

    whole = True  # every row flying, row i run i: the records are written by slices
    with np.errstate(all="ignore"):
        for k in range(kmax + 1):
            whole = whole and bool(active.all())
            if not whole and 0 < active.sum() <= COMPACT_FRACTION * g.size:  # drop the rows of the runs that ended
                keep = rows[active]
                loop, g, z, held = loop.take(keep), g[keep], z[keep], take_held(held, keep)
                steps_g = steps[g]
                stepper.take(keep)
                active, rows = np.ones(keep.size, dtype=bool), np.arange(keep.size)
            t = np.full(g.size, k * dt)
            sample = None
            if hold_steps and k % hold_steps == 0:
                u_h, sch_h, _ = loop.command(t, z)
                held = (u_h, sch_h)
            if held is not None:
                sample = held[1]
            ev = loop.evaluate(t, z, held=held, frozen=True)
            a = slice(None) if whole else rows[active]
            ga = a if whole else g[a]
            record(k, a, ev, z, ev.u_cmd, sample)
            FRZ[ga, k] = ev.frozen[a]
            k_done[ga] = k
            left = _left(ev, active)
            for i in left:  # the state at the interval's start is outside the plant's envelope
                how[g[i]], msg[g[i]] = "left envelope", (f"stopped at t = {stepper.stop_time(k, int(steps[g[i]])):.3f}"
                                                         f" s: {ev.left[i]}")
                active[i] = False
            active &= k < steps_g
            if not active.any():
                break
            z_new, stops = stepper.advance(loop, k, t, z, ev, active, g, held)
            z = z_new
            for i, why, text in stops:
                how[g[i]], msg[g[i]] = why, text
                active[i] = False
                if not np.all(np.isfinite(z[i])):
                    z[i] = Z[g[i], k]  # keep a finite state in the batch (the run is stopped)
            if not np.isfinite(z).all():
                bad = active & ~np.isfinite(z).all(axis=1)
                for i in rows[bad]:
                    how[g[i]], msg[g[i]] = "non-finite", f"stopped at t = {k * dt:.3f} s: non-finite state"
                    z[i] = Z[g[i], k]  # keep a finite state in the batch (the run is stopped)
                active &= ~bad
            if loop.end is not None:
                t_end = np.full(g.size, (k + 1) * dt)
                ended = active & loop.end(t_end, z[:, :n])
                if ended.any():
                    e = rows[ended]
                    ge = g[e]
                    ev_end = loop.evaluate(t_end, z)
                    record(k + 1, e, ev_end, z, ev_end.u_cmd)
                    k_done[ge] = k + 1
                    for i in e:
                        how[g[i]] = "ended"
                        msg[g[i]] = f"ended at t = {(k + 1) * dt:.3f} s: {loop.end.reason(int(i))}"
                    active &= ~ended
            if on_interval is not None:
                on_interval()
    h_min, h_max = stepper.step_range(k_done)
    return PassResult(Z, U_cmd, U, SAT, Rr, OUT, FRZ, k_done, how, msg, h_min, h_max, P, B, stepper.extra())


def record_array(shape: tuple[int, ...]) -> np.ndarray:
    """A zero float array for a pass's records, in small pages where the platform allows it.

    A pass writes its records one sample at a time across every run, so its first touch of each
    page is a page fault; for arrays numpy backs with transparent huge pages (Linux, above 4 MB) each
    fault may compact and zero 2 MB, measured at about 0.4 s per 144 MB of a 200-landing pass against
    0.09 s in 4 kB pages.  The array is an anonymous mapping advised MADV_NOHUGEPAGE (this array only;
    no process-wide setting), zero-filled by the system; elsewhere, and for small arrays, np.zeros."""
    import mmap

    nbytes = int(np.prod(shape)) * 8
    advice = getattr(mmap, "MADV_NOHUGEPAGE", None)
    if nbytes < (1 << 22) or advice is None:
        return np.zeros(shape)
    buf = mmap.mmap(-1, nbytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    buf.madvise(advice)
    return np.frombuffer(buf, dtype=float).reshape(shape)


def _left(ev, active: np.ndarray) -> list[int]:
    """The active rows whose plant could not be evaluated at the interval's start."""
    if ev.left is None:
        return []
    return [i for i, why in enumerate(ev.left) if why is not None and active[i]]

