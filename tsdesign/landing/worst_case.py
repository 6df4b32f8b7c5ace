"""Worst cases: the dispersions that bring a requirement closest to (or past) its limit, by a
global search over the dispersion box (``tsdesign worst-case``).

The search is scipy's differential evolution (Storn & Price 1997) over the box of
:class:`~.rare.DispersionSpace` of the landing (a uniform's bounds; a normal's clipping range of Table 5;
under the benchmark's protocol also the runway altitude, ISA deviation and LOC displacement), every generation flown
as one batch of landings (``vectorized``), minimising the requirement's margin
m = min(quantity − low, high − quantity) to its allowed interval (a landing that does not touch
down has the worst margin).  The turbulence and ILS-noise realisation is held (one disturbance
seed), so the objective is a function of the parameters alone.  The best cases found are re-flown
with their trajectories and kept (``worst_cases.json``) as regression cases.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .rare import DispersionSpace

__all__ = ["BOX", "search_worst", "worst_landings"]

# the search box of the "campaign" dispersions (rare.DIMENSIONS, SI): a uniform's bounds; a normal's clipping
# range of [CALC] Table 5 (winds 10 kt tail .. 30 kt head and ±20 kt across, runway slope ±2 %, glide slope
# -3.15 .. -2.85 deg); under the benchmark's protocol the box is its space's (rare.DispersionSpace.box)
BOX = DispersionSpace().box
_FAIL = 1e6  # the margin a landing that did not touch down is given (finite: the optimiser needs numbers)


def search_worst(objective: Callable[[np.ndarray], np.ndarray], bounds, *, budget: int, seed: int = 0,
                 popsize: int = 20) -> dict[str, Any]:
    """Minimise ``objective`` ((S, d) points -> S values) over ``bounds`` with at most about
    ``budget`` evaluations (differential evolution, one call per generation); returns the best
    point and value, the evaluations spent and every evaluated (point, value)."""
    from scipy.optimize import differential_evolution

    d = len(bounds)
    if not (isinstance(budget, int) and budget >= 2 * popsize * d):
        raise InvalidInput(f"--budget must be an integer >= {2 * popsize * d} (two generations of "
                           f"{popsize * d} for {d} parameters), got {budget!r}")
    seen_x: list[np.ndarray] = []
    seen_f: list[np.ndarray] = []

    def batch(xt: np.ndarray) -> np.ndarray:  # scipy's vectorised call: xt is (d, S)
        pts = np.atleast_2d(xt.T) if xt.ndim == 2 else xt[None]
        f = np.asarray(objective(pts), dtype=float)
        seen_x.append(pts)
        seen_f.append(f)
        return f

    maxiter = max(1, budget // (popsize * d) - 1)
    res = differential_evolution(batch, bounds, maxiter=maxiter, popsize=popsize, seed=seed, polish=False,
                                 vectorized=True, updating="deferred", tol=0.0, atol=0.0)
    X, F = np.concatenate(seen_x), np.concatenate(seen_f)
    return {"x": res.x, "f": float(res.fun), "evaluations": int(F.size), "points": X, "values": F,
            "message": str(res.message)}


def worst_landings(bundle, quantity: str, low: float, high: float, *, budget: int, seed: int = 0,
                   disturbance_seed: int = 0, keep: int = 3) -> dict[str, Any]:
    """The search of :func:`search_worst` on landings: the margin of ``quantity`` to its allowed
    interval [low, high], min(q − low, high − q) (a one-sided requirement has low = −∞); returns
    the ``keep`` best distinct cases (their parameters and margins) and the search's figures."""
    from .flight import fly_landings

    space = DispersionSpace.of(bundle.settings)
    names, box = space.names, space.box

    def params(x: np.ndarray) -> list[dict[str, Any]]:
        return space.from_box(x, disturbance_seed)

    def margin(x: np.ndarray) -> np.ndarray:
        out = np.empty(len(x))
        for i, r in enumerate(fly_landings(bundle, params(x))):
            q = r.get(quantity)
            if r.get("status") != "touched down" or q is None or not math.isfinite(q):
                out[i] = -_FAIL
            else:
                out[i] = min(q - low, high - q)
        return out

    found = search_worst(margin, box, budget=budget, seed=seed)
    order = np.argsort(found["values"], kind="stable")
    cases, seen = [], set()
    for k in order:
        key = tuple(np.round(found["points"][k], 6))
        if key in seen:
            continue
        seen.add(key)
        cases.append({**params(found["points"][k][None])[0], "margin": float(found["values"][k])})
        if len(cases) == keep:
            break
    for i, c in enumerate(cases):
        c["run"] = i
    return {"quantity": quantity, "low": low, "high": high, "evaluations": found["evaluations"],
            "worst_margin": found["f"], "cases": cases, "message": found["message"],
            "box": {n: list(b) for n, b in zip(names, box, strict=True)}, "dispersions": space.dispersions}
