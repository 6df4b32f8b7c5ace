"""nonPDC-phi: the law u = F(β)X(β)⁻¹ξ + N(β)r with the dual fuzzy Lyapunov
function V = ξᵀX(β)⁻¹ξ (Guerra & Vermeiren 2004) and the derivative bound
Σ_k φ_k (X_k + Y) (Mozelli et al. 2009), valid while |β̇_k| ≤ φ_k."""

from __future__ import annotations

from typing import Any, final

import numpy as np

from ._dual import DualCondition
from .base import CITATIONS, LMI, Gains

__all__ = ["NonPDCPhi"]


@final
class NonPDCPhi(DualCondition):
    name = "nonPDC-phi"
    certifies = ("stability and the H-infinity bound for |d beta_k/dt| <= phi_k (dual fuzzy Lyapunov "
                 "function, non-PDC law); local")
    needs_phi = True
    lmi_label = "Upsilon"

    def lyapunov(self, aug) -> dict[str, Any]:
        import cvxpy as cp

        na = aug.n_a
        V = {"Xs": [cp.Variable((na, na), symmetric=True, name=f"X{k}") for k in range(aug.r)],
             "Y": cp.Variable((na, na), symmetric=True, name="Y")}
        if self.lifted(aug):
            V["Dphi"] = cp.Variable((na, na), symmetric=True, name="Dphi")
        return V

    def derivative_term(self, aug, V, backend):
        if backend == "cvxpy" and "Dphi" in V:
            return V["Dphi"]
        return self._phi_term(self.phi_vector(aug.r), V["Xs"], V["Y"])

    def equalities(self, aug, V):
        if "Dphi" not in V:
            return []
        return [V["Dphi"] == self._phi_term(self.phi_vector(aug.r), V["Xs"], V["Y"])]

    def positivity(self, aug, V) -> list[LMI]:
        return ([LMI(f"X[{k + 1}]", ">", V["Xs"][k]) for k in range(aug.r)]
                + [LMI(f"X[{k + 1}]+Y", ">=", V["Xs"][k] + V["Y"]) for k in range(aug.r)])

    def gains(self, aug, values) -> Gains:
        Xs, Fs = list(values["Xs"][:aug.r]), list(values["Fs"])
        K = [np.linalg.solve(X.T, F.T).T for X, F in zip(Xs, Fs, strict=True)]
        return Gains(K=K, cond=float(max(np.linalg.cond(X) for X in Xs)), F=Fs, X=Xs)

    def citations(self):
        return [CITATIONS["phi"], CITATIONS["nonPDC"], CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"]]
