"""An H2 bound on the disturbance channel, beside the H∞ bound (mixed H2/H∞).

``synthesize(aug, ..., h2_bound=ν)`` on an augmented system with disturbance inputs w
(``model_reference(..., disturbance_input=B_w)``) adds to the condition's LMIs

    [[W, C_z X + D_zu F_j], [·, X]] ≻ 0          (every vertex j; eq. H2-2)
    trace W < ν²                                (eq. H2-3)

with X the condition's one Lyapunov matrix (quadratic PDC, lti).  The third inequality H2 needs,

    He(Ā(β) X + B̄_u(β) F(β)) + B̄_w(β) B̄_w(β)ᵀ ≺ 0     (eq. H2-1)

with B̄_w the columns of w (N_j does not act on w, so D_zw = 0 there), is already implied by the
dual H∞ LMIs: their relaxed double sum at any β, Schur-complemented on its −I block, is
He(A_cl X) + B_cl B_clᵀ ≺ 0 with B_cl all of [r; w]'s columns.  For every frozen β the closed
loop's controllability Gramian is therefore below X, so ‖T_wz(β)‖₂² = trace(C_cl Σ C_clᵀ) ≤ trace W ≤ ν²; for
arbitrarily time-varying β the state covariance under unit-intensity white noise w stays below X
(if it starts there), so the stationary E[zᵀz] ≤ ν² too (docs/disturbance_channels.md, §3).
γ keeps its meaning: the H∞ bound from [r; w] to z.

Checked against :func:`h2_norm` (a Lyapunov equation, independent of the LMIs) on frozen loops,
and, for one LTI model, against the Riccati optimum of H2 state feedback (tests/test_h2.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .conditions.base import LMI
from .conditions.blocks import symmetric
from .design_record import Design
from .reference import AugmentedTS

__all__ = ["H2Bound", "frozen_h2", "h2_norm"]


def h2_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    """‖C(sI − A)⁻¹B‖₂ = √trace(C Σ Cᵀ) with A Σ + Σ Aᵀ + B Bᵀ = 0 (inf if A is not Hurwitz)."""
    from scipy.linalg import solve_continuous_lyapunov

    A, B, C = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C))
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return math.inf
    S = solve_continuous_lyapunov(A, -B @ B.T)
    return float(math.sqrt(max(float(np.trace(C @ S @ C.T)), 0.0)))


def frozen_h2(design: Design, aug: AugmentedTS, grid: int = 5) -> dict[str, Any]:
    """‖T_wz‖₂ of the loop frozen at each vertex and on a grid of premise points
    (:func:`~tsdesign.lmi.analysis.frozen_hinf`'s points), beside the design's bound."""
    from .analysis import frozen_closed_loop

    ts = aug.ts_model
    betas = [np.eye(aug.r)[i] for i in range(aug.r)]
    if ts.modes:
        axes = [np.linspace(lo, hi, int(grid)) for lo, hi in ts.bounds]
        P = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(axes))
        betas += list(ts.weights(P))
    norms = []
    for b in betas:
        A, B, C, _ = frozen_closed_loop(design, aug, b)
        norms.append(h2_norm(A, B[:, aug.n_r:], C))
    bound = (design.constraints or {}).get("h2_bound", {}).get("nu")
    return {"norms": np.array(norms), "max": float(np.max(norms)), "points": len(betas), "nu": bound}


@dataclass(frozen=True)
class H2Bound:
    """‖T_wz(β)‖₂ ≤ ``nu`` for every frozen β (module docstring), the disturbances ``names``."""

    nu: float
    names: tuple[str, ...] = ()

    @classmethod
    def for_design(cls, nu: float, aug: AugmentedTS) -> H2Bound:
        """The bound checked against ``aug`` (which must have disturbance inputs)."""
        if not (isinstance(nu, int | float) and math.isfinite(nu) and nu > 0):
            raise InvalidInput(f"h2_bound must be a positive number (the H2 norm allowed from w to z), got {nu!r}")
        if aug.n_w == 0:
            raise InvalidInput("h2_bound needs disturbance inputs: build the augmented system with "
                               "model_reference(..., disturbance_input=B_w)")
        return cls(float(nu), tuple(aug.disturbance_names))

    def as_dict(self) -> dict[str, Any]:
        return {"nu": self.nu, "disturbances": list(self.names),
                "certifies": "||T_wz||_2 <= nu for every frozen weight vector, and E[z'z] <= nu^2 under "
                             "unit white noise w for arbitrarily time-varying weights (one Lyapunov matrix)"}

    def lmis(self, aug: AugmentedTS, X: Any, Fs: list[Any], W: Any, backend: str) -> list[LMI]:
        """Eqs. (H2-2)-(H2-3) of the module docstring; (H2-1) is the dual H∞ LMIs' own Schur complement."""
        out = []
        for j, F in enumerate(Fs):
            out.append(LMI(f"h2out[{j + 1}]", ">", symmetric([[W], [(aug.Cz @ X + aug.Dzu @ F).T, X]], backend)))
        tr = W[0, 0] if W.shape[0] == 1 else sum(W[k, k] for k in range(W.shape[0]))
        level = self.nu ** 2 - tr
        out.append(LMI("h2trace", ">", np.array([[level]]) if backend == "numpy" else _one_by_one(level)))
        return out


def _one_by_one(expr: Any) -> Any:
    """A cvxpy scalar as a 1×1 symmetric matrix expression."""
    import cvxpy as cp

    return cp.reshape(expr, (1, 1), order="F")
