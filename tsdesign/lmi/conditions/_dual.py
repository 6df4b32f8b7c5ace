"""What the dual (V = ξᵀX⁻¹ξ) conditions share: variables X_j, F_j, the
Υ_ij LMIs (:func:`~.blocks.upsilon_blocks`) and the gains K_j = F_j X_j⁻¹."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import LMI, Condition, Gains, relaxation_pairs
from .blocks import symmetric, upsilon_blocks

__all__ = ["DualCondition"]


class DualCondition(Condition):
    """Base of quadratic, lti and nonPDC-phi (not registered itself)."""

    lmi_label = "Xi"
    supports_sector = True

    def lyapunov(self, aug) -> dict[str, Any]:
        """The cvxpy variables ``Xs`` (r matrices, possibly one repeated) and extras."""
        import cvxpy as cp

        X = cp.Variable((aug.n_a, aug.n_a), symmetric=True, name="X")
        return {"Xs": [X] * aug.r}

    def derivative_term(self, aug, V, backend) -> Any:
        return None

    def positivity(self, aug, V) -> list[LMI]:
        return [LMI("X[1]", ">", V["Xs"][0])]

    def variables(self, aug) -> dict[str, Any]:
        import cvxpy as cp

        V = self._common_variables(aug)
        V.update(self.lyapunov(aug))
        V["Fs"] = [cp.Variable((aug.m, aug.n_a), name=f"F{j}") for j in range(aug.r)]
        if self.h2 is not None:
            V["W_h2"] = cp.Variable((aug.n_z, aug.n_z), symmetric=True, name="W_h2")
        return V

    def lmis(self, aug, V, mu, backend) -> list[LMI]:
        Xs, Fs, N, delta = V["Xs"], V["Fs"], V["N"], V["delta"]
        Xphi = self.derivative_term(aug, V, backend)
        out = []
        for name, terms in relaxation_pairs(aug.r, self.relaxation):
            mats = [c * symmetric(upsilon_blocks(aug, i, j, Xs[j], Fs[j], N[j], delta, Xphi, backend), backend)
                    for i, j, c in terms]
            out.append(LMI(f"{self.lmi_label}{name}", "<", sum(mats[1:], mats[0])))
        return (out + self.positivity(aug, V) + self.region_lmis(aug, V, mu, backend)
                + self.input_bound_lmis(V, backend) + self.gain_bound_lmis(V, backend) + self.h2_lmis(aug, V, backend))

    def h2_lmis(self, aug, V, backend) -> list[LMI]:
        """The H2 bound's LMIs (:mod:`tsdesign.lmi.h2`; none without one)."""
        if self.h2 is None:
            return []
        return self.h2.lmis(aug, V["Xs"][0], V["Fs"], V["W_h2"], backend)

    def gain_factors(self, V):
        """K_j = F_j X⁻¹ (the law's gains, :meth:`gains`, read the first X)."""
        return [(V["Xs"][0], F) for F in V["Fs"]]

    def bound_matrices(self, V):
        """X_j, F_j: V = ξᵀX(β)⁻¹ξ, u = F(β)X(β)⁻¹ξ (:mod:`tsdesign.lmi.input_bounds`)."""
        return V["Xs"], V["Fs"], None

    def region_lmis(self, aug, V, mu, backend) -> list[LMI]:
        """Chilali & Gahinet's region LMIs with the H∞ matrices X_j, F_j (:mod:`tsdesign.lmi.regions`)."""
        if self.region is None:
            return []
        import math

        from ..regions import movable_A

        reg, Xs, Fs = self.region, V["Xs"], V["Fs"]
        A = movable_A(aug, reg)
        blocks = []
        if reg.min_decay > 0:
            alpha = reg.min_decay
            blocks.append(("decay", lambda AX, X: AX + AX.T + 2.0 * alpha * X))
        if reg.max_radius is not None:
            rho = float(reg.max_radius)
            blocks.append(("radius", lambda AX, X: symmetric([[-rho * X], [AX.T, -rho * X]], backend)))
        if reg.max_angle_deg is not None:
            sn, cs = math.sin(math.radians(reg.max_angle_deg)), math.cos(math.radians(reg.max_angle_deg))
            blocks.append(("sector", lambda AX, X: symmetric([[sn * (AX + AX.T)], [cs * (AX.T - AX),
                                                                                     sn * (AX + AX.T)]], backend)))
        out = []
        for name, terms in relaxation_pairs(aug.r, self.relaxation):
            for label, block in blocks:
                mats = [c * block(A[i] @ Xs[j] + aug.Bu[i] @ Fs[j], Xs[j]) for i, j, c in terms]
                out.append(LMI(f"{label}{name}", "<", sum(mats[1:], mats[0])))
        return out

    def gains(self, aug, values) -> Gains:
        X = values["Xs"][0]
        K = [np.linalg.solve(X.T, F.T).T for F in values["Fs"]]
        return Gains(K=K, cond=float(np.linalg.cond(X)))
