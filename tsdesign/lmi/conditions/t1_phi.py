"""T1-phi: Theorem 1 with rule-dependent P̃_k and the membership-derivative
term Δ = Σ_k φ_k (P̃_k + X) of Mozelli, Palhares & Avellar (2009), valid
while |β̇_k| ≤ φ_k."""

from __future__ import annotations

from typing import Any, final

from ._theorem1 import Theorem1
from .base import CITATIONS, PhiBound

__all__ = ["T1Phi"]


@final
class T1Phi(PhiBound, Theorem1):
    direct_assembly = True
    name = "T1-phi"
    certifies = ("stability and the H-infinity bound for weights with |d beta_k/dt| <= phi_k "
                 "(fuzzy Lyapunov function); local: phi must hold along the closed-loop trajectories")
    needs_phi = True

    rule_key, free_key = "P", "Xphi"

    def lyapunov(self, aug) -> dict[str, Any]:
        return self.phi_variables(aug)

    def positivity(self, aug, V):
        return super().positivity(aug, V) + self.bound_positivity(aug, V, "P")

    def citations(self):
        return [CITATIONS["T1"], CITATIONS["phi"], CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"]]
