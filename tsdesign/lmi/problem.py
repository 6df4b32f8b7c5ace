"""The cvxpy problem of a condition, and the balanced coordinates it is
solved in.

One :class:`Problem` is compiled once; μ is a ``cvxpy.Parameter``, so a new
μ re-solves without rebuilding.  Three objectives share the LMIs:

* design (default): minimise δ = γ² with strict LMIs ⪯ −εI / ⪰ εI and the
  non-strict ones ⪰ (ε/10)I (a sound tightening that keeps the numpy
  verification clear of solver round-off);
* back-off (``margin_delta``): δ fixed, the common margin t maximised
  (Θ ⪯ −tI, P ⪰ tI, t ≤ 1);
* diagnosis (``diagnose``): the bounded phase-1 problem, the largest common
  margin t with every decision variable in a box; t* < 0 means no strictly
  feasible point there.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from .conditions.base import LMI, Condition
from .coverage import scaled_by
from .reference import AugmentedTS
from .sdp import SOLVER_NAME
from .sdp_cvxpy import TsdesignIPM
from .verification import imposed_margin

__all__ = ["Problem", "ProblemInfo", "balance_vector", "balanced", "canonical_solver", "default_solver_options",
           "DIAG_BOX"]

DIAG_BOX = 1e6  # |decision variables| bound of the infeasibility diagnosis


def canonical_solver(name: str) -> str:
    """``"TSDESIGN-IPM"``/``"tsdesign_ipm"``... → :data:`SOLVER_NAME`; other names unchanged."""
    return SOLVER_NAME if name.upper().replace("-", "_") == SOLVER_NAME else name


def check_solver(name: str) -> str:
    """The canonical name of an SDP solver that is available here, or InvalidInput naming the choices."""
    import cvxpy as cp

    from ..errors import InvalidInput

    canon = canonical_solver(str(name))
    sdp_capable = {"CLARABEL", "SCS", "MOSEK", "CVXOPT", "COPT", "SDPA"}
    available = [SOLVER_NAME.replace("_", "-")] + [s for s in cp.installed_solvers() if s in sdp_capable]
    if canon != SOLVER_NAME and canon.upper() not in available:
        raise InvalidInput(f"solver {name!r} is not an SDP solver installed here; choose from {available}")
    return canon if canon == SOLVER_NAME else canon.upper()


def default_solver_options(solver: str) -> dict[str, Any]:
    """Clarabel: tolerances 1e-7 (ε = 1e-6 is ten times that); the IPM: relative gap 1e-5."""
    return {"CLARABEL": {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7, "max_iter": 100},
            SOLVER_NAME: {"tol_gap": 1e-5, "tol_feas": 1e-8, "max_iter": 100}}.get(solver, {})


def _solver_object(name: str) -> Any:
    """cvxpy's solver argument for ``name`` (our IPM is a custom solver object, new per problem)."""
    return TsdesignIPM() if canonical_solver(name) == SOLVER_NAME else name


def balance_vector(M: np.ndarray, max_sweeps: int = 50) -> np.ndarray:
    """Osborne balancing with powers of 2 and 1-norms (Parlett & Reinsch 1969):
    d such that diag(d) M diag(d)⁻¹ has comparable off-diagonal row and
    column sums; nodes without a row or a column stay at 1.

    Why not ``scipy.linalg.matrix_balance``: LAPACK's ``gebal`` (since 3.5)
    balances 2-norms and accepts a factor only if it reduces the sum by 5 %,
    so it converges to other powers of 2.  On the F-16 TS model both agree,
    but on the gain-schedule point V = 100 m/s, h = 2700 m gebal's scaling
    leaves Clarabel an answer that violates Ξ by 1.2e-6 (verification
    fails) where this one verifies with margin 1e-6 (tests/test_lmi.py).
    """
    M = np.abs(np.asarray(M, dtype=float)).copy()
    np.fill_diagonal(M, 0.0)
    n = M.shape[0]
    d = np.ones(n)
    for _ in range(max_sweeps):
        changed = False
        for k in range(n):
            c = M[:, k].sum()
            r = M[k, :].sum()
            if c == 0.0 or r == 0.0:
                continue
            f = 2.0 ** np.round(0.5 * np.log2(r / c))
            if f != 1.0:
                # d_k -> d_k / f: row k scaled by 1/f, column k by f
                M[k, :] /= f
                M[:, k] *= f
                d[k] /= f
                changed = True
        if not changed:
            break
    return d


def balanced(aug: AugmentedTS) -> tuple[AugmentedTS, np.ndarray]:
    """The augmented system in balanced state coordinates ξ = T ξ_s (T
    diagonal, powers of 2).

    The balanced graph is Σ|Ā_i| (mean over rules) plus a port node linked
    to the states through B̄_u, B̄_w (in) and C_z (out), so the integral
    states (no column in Ā) are balanced through C_z (:func:`balance_vector`).
    The H∞ problem is unchanged (a similarity of the state); only its
    numerical conditioning improves."""
    na = aug.n_a
    G = np.zeros((na + 1, na + 1))
    G[:na, :na] = np.mean(np.abs(aug.A), axis=0)
    G[:na, na] = np.mean(np.abs(aug.Bu), axis=0).sum(axis=1) + np.mean(np.abs(aug.Bw0), axis=0).sum(axis=1)
    G[na, :na] = np.abs(aug.Cz).sum(axis=0)
    d = balance_vector(G)
    d = d[:na] / d[na]  # the port keeps its scale
    t = 1.0 / d  # xi = T xi_s with xi_s = D xi, D = T^-1
    return scaled_by(aug, t), t


def values_of(V: dict[str, Any], value: Callable[[Any], Any] = lambda obj: obj.value) -> dict[str, Any]:
    """The values of the problem's variables V as numpy arrays (δ a float, None
    where ``value`` has none); ``value`` reads one variable or parameter (cvxpy's
    ``.value`` by default; the direct route reads its solution vector)."""

    def conv(obj: Any, scalar: bool = False) -> Any:
        v = value(obj)
        if v is None:
            return None
        return float(v) if scalar else np.asarray(v, dtype=float)

    return {k: [conv(o) for o in v] if isinstance(v, list) else conv(v, scalar=k == "delta") for k, v in V.items()}


def _holds(lmi: LMI, margin: Any) -> Any:
    """The cvxpy constraint of ``lmi`` with ``margin`` (a number or an expression):
    M ⪯ −margin·I for '<', M ⪰ margin·I otherwise."""
    I = np.eye(lmi.matrix.shape[0])
    return lmi.matrix << -margin * I if lmi.sense == "<" else lmi.matrix >> margin * I


class ProblemInfo:
    """What both problem routes (cvxpy, :class:`~tsdesign.lmi.direct.DirectProblem`)
    report: the LMI names and sizes, and the input-bound level they share."""

    names: list[tuple[str, str, int]]
    V: dict[str, Any]

    @property
    def n_lmis(self) -> int:
        return len(self.names)

    @property
    def lmi_size(self) -> int:
        return max(s for _, _, s in self.names)

    def set_level(self, level: float) -> None:
        """The input-bound level ρ of the next solves (:mod:`tsdesign.lmi.input_bounds`)."""
        self.V["level"].value = float(level)
        self.V["inv_level"].value = 1.0 / float(level)


class Problem(ProblemInfo):
    """One compiled cvxpy problem of ``condition`` on ``aug`` (module docstring)."""

    def __init__(self, aug: AugmentedTS, condition: Condition, eps: float, solver: str,
                 solver_opts: dict[str, Any], *, margin_delta: float | None = None, diagnose: bool = False):
        import cvxpy as cp

        self.aug, self.condition = aug, condition
        self.solver, self.solver_opts = solver, solver_opts
        # one solver object per problem: cvxpy keys its compiled chain on it, so a new μ re-solves only
        self._solver_arg = _solver_object(solver)
        self.mu = cp.Parameter(nonneg=True, name="mu", value=0.1)
        self.V = condition.variables(aug)
        lm = condition.lmis(aug, self.V, self.mu, "cvxpy")
        self.names = [(x.name, x.sense, int(x.matrix.shape[0])) for x in lm]
        cons = list(condition.equalities(aug, self.V))
        if diagnose or margin_delta is not None:
            self.t = cp.Variable(name="t")
            # the common margin t on the strict LMIs; the non-strict ones at 0 (diagnosis) or as imposed (back-off)
            nonstrict = 0.0 if diagnose else imposed_margin(">=", eps)
            cons += [_holds(x, self.t if x.sense in ("<", ">") else nonstrict) for x in lm]
            if diagnose:
                cons += [cp.abs(v) <= DIAG_BOX for v in self.problem_variables()]
            else:
                self.delta_fixed = cp.Parameter(nonneg=True, value=margin_delta)
                cons.append(self.V["delta"] == self.delta_fixed)
            cons.append(self.t <= 1.0)  # the constraints in the order they always had
            objective = cp.Maximize(self.t)
        else:
            cons += [_holds(x, imposed_margin(x.sense, eps)) for x in lm]
            objective = cp.Minimize(self.V["delta"])
        self.problem = cp.Problem(objective, cons)

    def problem_variables(self) -> list[Any]:
        import cvxpy as cp

        seen, out = set(), []
        for v in self.V.values():
            for x in (v if isinstance(v, list) else [v]):
                for var in (x.variables() if isinstance(x, cp.Expression) else [x]):
                    if var.id not in seen:
                        seen.add(var.id)
                        out.append(var)
        return out

    def solve(self, mu: float | None) -> dict[str, Any]:
        """Solve at μ; returns status, error, values (numpy), compile_s, solve_s, wall_s, iters."""
        import cvxpy as cp

        if mu is not None:
            self.mu.value = float(mu)
        t0 = time.perf_counter()
        status, error = None, ""
        try:
            with warnings.catch_warnings():  # "may be inaccurate": we verify every point ourselves
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                self.problem.solve(solver=self._solver_arg, **self.solver_opts)
            status = self.problem.status
        except cp.error.SolverError as exc:
            status, error = "solver_error", str(exc)
        wall = time.perf_counter() - t0
        stats = self.problem.solver_stats if status != "solver_error" else None  # stale after an error
        comp = float(self.problem.compilation_time or 0.0)
        solve_t = float(stats.solve_time) if stats is not None and stats.solve_time is not None else wall - comp
        iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else None
        return {"status": status, "error": error, "values": values_of(self.V), "compile_s": comp,
                "solve_s": solve_t, "wall_s": wall, "iters": iters}
