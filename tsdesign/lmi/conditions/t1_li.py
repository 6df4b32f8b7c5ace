"""T1-LI: Theorem 1 with the line-integral Lyapunov structure of Rhee & Won
(2006): P̃_i = M0 + D_i with D_i diagonal on the premise states and tied
along each premise dimension; refused unless the construction applies."""

from __future__ import annotations

from typing import Any, final

import numpy as np

from ...errors import InvalidInput
from ..reference import AugmentedTS
from ._theorem1 import Theorem1
from .base import CITATIONS

__all__ = ["T1LI", "line_integral_ties"]


def line_integral_ties(aug: AugmentedTS) -> list[list[int | None]]:
    """For every rule i and augmented state k, the index of the tied diagonal
    parameter (the rule's index along the premise dimension of ξ_k), or None
    if ξ_k is not a premise (rule-independent diagonal).

    Raises ValueError when the line-integral conditions cannot hold
    (docs/theorem1.md, the line-integral conditions 1 and 3)."""
    ts = aug.ts_model
    if ts.offsets is not None:
        raise InvalidInput(
            "T1-LI is not valid for this model: the certified state is x - x0(p) while the premises are p "
            "themselves (offset model of [C] eq. 14), so V is not a line integral (docs/theorem1.md, "
            "line-integral condition 3)")
    if ts.premise_states is None or not ts.modes:
        raise InvalidInput("T1-LI needs premises that are state components (TSModel.premise_states), "
                         "line-integral condition 1 of docs/theorem1.md")
    if len(set(ts.premise_states)) != len(ts.premise_states):
        raise InvalidInput("T1-LI needs each premise to be a different state component")
    multi = np.array(np.unravel_index(np.arange(ts.n_vertices), ts.shape)).T  # (r, P)
    out = []
    for i in range(aug.r):
        row: list[int | None] = [None] * aug.n_a
        for n_, s in enumerate(ts.premise_states):
            row[ts.state_names.index(s)] = int(multi[i, n_])
        out.append(row)
    return out


@final
class T1LI(Theorem1):
    name = "T1-LI"
    certifies = ("stability and the H-infinity bound for time-varying weights (line-integral Lyapunov function; "
                 "premises are components of the certified state, R diagonal on them, tied diagonals)")

    def check(self, aug: AugmentedTS) -> None:
        line_integral_ties(aug)

    def finsler_matrix(self, aug: AugmentedTS) -> Any:
        import cvxpy as cp

        na = aug.n_a
        ties = line_integral_ties(aug)
        # R block-diagonal: diagonal on the premise states, full on the others, zero between the
        # groups.  Then R^-T (M0 + D_i) R^-1 keeps "constant off-diagonal + premise-only diagonal"
        # (line-integral condition 1).  A fully diagonal R zeroes the (e_i, e_i) entry of
        # -He(A R + B S) (A and B have zero e_i diagonal rows), which makes Theta infeasible for
        # every plant with integral action.
        prem = sorted({k for row in ties for k in range(na) if row[k] is not None})
        rest = [k for k in range(na) if k not in prem]
        rd = cp.Variable(len(prem), name="Rdiag")
        W = cp.Variable((len(rest), len(rest)), name="Rrest")
        Ep = np.zeros((na, len(prem)))
        Ep[prem, np.arange(len(prem))] = 1.0
        Er = np.zeros((na, len(rest)))
        Er[rest, np.arange(len(rest))] = 1.0
        return Ep @ cp.diag(rd) @ Ep.T + Er @ W @ Er.T

    def lyapunov(self, aug: AugmentedTS) -> dict[str, Any]:
        import cvxpy as cp

        na = aug.n_a
        ts = aug.ts_model
        ties = line_integral_ties(aug)
        M0 = cp.Variable((na, na), symmetric=True, name="M0")
        premise_index = [ts.state_names.index(s) for s in ts.premise_states]
        c = {}
        for k in range(na):
            if any(row[k] is not None for row in ties):
                c[k] = cp.Variable(ts.shape[premise_index.index(k)], name=f"c{k}")
        P = []
        for i in range(aug.r):
            Pi = M0
            for k in range(na):
                if ties[i][k] is not None:
                    E = np.zeros((na, na))
                    E[k, k] = 1.0
                    Pi = Pi + c[k][ties[i][k]] * E
            P.append(Pi)
        return {"P": P}

    def citations(self):
        return [CITATIONS["T1"], CITATIONS["LI"], CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"]]
