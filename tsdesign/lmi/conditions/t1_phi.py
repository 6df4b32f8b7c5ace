"""T1-phi: Theorem 1 with rule-dependent P̃_k and the membership-derivative
term Δ = Σ_k φ_k (P̃_k + X) of Mozelli, Palhares & Avellar (2009), valid
while |β̇_k| ≤ φ_k."""

from __future__ import annotations

from typing import Any, final

from ._theorem1 import Theorem1
from .base import CITATIONS, LMI

__all__ = ["T1Phi"]


@final
class T1Phi(Theorem1):
    name = "T1-phi"
    certifies = ("stability and the H-infinity bound for weights with |d beta_k/dt| <= phi_k "
                 "(fuzzy Lyapunov function); local: phi must hold along the closed-loop trajectories")
    needs_phi = True

    def lyapunov(self, aug) -> dict[str, Any]:
        import cvxpy as cp

        na = aug.n_a
        V = {"P": [cp.Variable((na, na), symmetric=True, name=f"P{k}") for k in range(aug.r)],
             "Xphi": cp.Variable((na, na), symmetric=True, name="Xphi")}
        if self.lifted(aug):
            # the term enters every Θ; as its own variable (tied by an equality) each LMI touches
            # one symmetric matrix instead of all r P_k, which cuts the interior-point solver's
            # Schur complement by ~(r n^2/2)^2 per block
            V["Dphi"] = cp.Variable((na, na), symmetric=True, name="Dphi")
        return V

    def derivative_term(self, aug, V, backend):
        if backend == "cvxpy" and "Dphi" in V:
            return V["Dphi"]
        return self._phi_term(self.phi_vector(aug.r), V["P"], V["Xphi"])

    def equalities(self, aug, V):
        if "Dphi" not in V:
            return []
        return [V["Dphi"] == self._phi_term(self.phi_vector(aug.r), V["P"], V["Xphi"])]

    def positivity(self, aug, V):
        return super().positivity(aug, V) + [LMI(f"P[{k + 1}]+X", ">=", V["P"][k] + V["Xphi"])
                                             for k in range(aug.r)]

    def citations(self):
        return [CITATIONS["T1"], CITATIONS["phi"], CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"]]
