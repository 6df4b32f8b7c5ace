"""What the Theorem 1 conditions share: the Finsler variables R, S_j, the
Θ_ij LMIs of [C] eq. (6) (corrected, :func:`~.blocks.theta_blocks`) and the
gains K_j = S_j R⁻¹.  The variants differ only in the Lyapunov matrices P̃_i
and the membership-derivative term Δ."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..reference import AugmentedTS
from .base import CITATIONS, LMI, Condition, Gains, relaxation_pairs
from .blocks import block, symmetric, theta_blocks

__all__ = ["Theorem1"]


class Theorem1(Condition):
    """Base of T1-Q, T1-phi, T1-LI and T1-printed (not registered itself)."""

    uses_mu = True
    supports_sector = True

    def lyapunov(self, aug: AugmentedTS) -> dict[str, Any]:
        """The cvxpy Lyapunov variables: ``P`` (a list of r matrices) and any extras."""
        raise NotImplementedError

    def finsler_matrix(self, aug: AugmentedTS) -> Any:
        """The slack matrix R of the Finsler form (full by default)."""
        import cvxpy as cp

        return cp.Variable((aug.n_a, aug.n_a), name="R")

    def derivative_term(self, aug: AugmentedTS, V: dict[str, Any], backend: str) -> Any:
        """Δ of the (1,1) block, or None."""
        return None

    def positivity(self, aug: AugmentedTS, V: dict[str, Any]) -> list[LMI]:
        """P̃_k ≻ 0 for the distinct Lyapunov matrices."""
        return [LMI(f"P[{k + 1}]", ">", V["P"][k]) for k in range(len(V["P"]))]

    def variables(self, aug: AugmentedTS) -> dict[str, Any]:
        import cvxpy as cp

        V = self._common_variables(aug)
        V["R"] = self.finsler_matrix(aug)
        V.update(self.lyapunov(aug))
        V["S"] = [cp.Variable((aug.m, aug.n_a), name=f"S{j}") for j in range(aug.r)]
        if self.region is not None:
            na = aug.n_a
            if self.region.min_decay > 0:
                V["P_decay"] = cp.Variable((na, na), symmetric=True, name="P_decay")
            if self.region.max_radius is not None:
                V["X_radius"] = cp.Variable((na, na), symmetric=True, name="X_radius")
            if self.region.max_angle_deg is not None:
                V["P_sector"] = cp.Variable((2 * na, 2 * na), symmetric=True, name="P_sector")
        return V

    def lmis(self, aug, V, mu, backend) -> list[LMI]:
        R, S, N, delta, P = V["R"], V["S"], V["N"], V["delta"], V["P"]
        Delta = self.derivative_term(aug, V, backend)
        out = []
        for name, terms in relaxation_pairs(aug.r, self.relaxation):
            mats = [c * symmetric(theta_blocks(aug, i, j, R, S[j], N[j], P[i], delta, mu, Delta, backend), backend)
                    for i, j, c in terms]
            out.append(LMI(f"Theta{name}", "<", sum(mats[1:], mats[0])))
        return (out + self.positivity(aug, V) + self.region_lmis(aug, V, mu, backend)
                + self.input_bound_lmis(V, backend) + self.gain_bound_lmis(V, backend))

    def gain_factors(self, V):
        """K_j = S_j R⁻¹ = (−S_j)(−R)⁻¹ (one R for every rule; Theorem 1's LMIs make R + Rᵀ ≺ 0, so
        the bound is written on −R, whose symmetric part is positive)."""
        return [(-1.0 * V["R"], -1.0 * S) for S in V["S"]]

    def bound_matrices(self, V):
        """P̃_j, S_j and R: V = ηᵀP̃(β)η, u = S(β)η with η = R⁻¹ξ (:mod:`tsdesign.lmi.input_bounds`)."""
        return V["P"], V["S"], V["R"]

    def region_lmis(self, aug, V, mu, backend) -> list[LMI]:
        """Decay rate and disk in Theorem 1's variables (R, S_j): :mod:`tsdesign.lmi.regions`."""
        if self.region is None:
            return []
        from ..regions import movable_A

        reg, R, S = self.region, V["R"], V["S"]
        A = movable_A(aug, reg)
        out = []
        for name, terms in relaxation_pairs(aug.r, self.relaxation):
            if reg.min_decay > 0:
                mats = []
                for i, j, c in terms:
                    AR = A[i] @ R + aug.Bu[i] @ S[j] + reg.min_decay * R
                    mats.append(c * symmetric([[-(AR + AR.T)], [V["P_decay"] + R.T - mu * AR, mu * (R + R.T)]],
                                              backend))
                out.append(LMI(f"decay{name}", "<", sum(mats[1:], mats[0])))
            if reg.max_radius is not None:
                rho = float(reg.max_radius)
                mats = []
                for i, j, c in terms:
                    AR = A[i] @ R + aug.Bu[i] @ S[j]
                    mats.append(c * symmetric([[-rho * V["X_radius"]], [AR.T, rho * (R + R.T + V["X_radius"])]],
                                              backend))
                out.append(LMI(f"radius{name}", "<", sum(mats[1:], mats[0])))
            if reg.max_angle_deg is not None:  # Θ ⊗ A_cl Hurwitz, in the decay's Finsler form (regions.py)
                th = math.radians(reg.max_angle_deg)
                Th = np.array([[math.sin(th), math.cos(th)], [-math.cos(th), math.sin(th)]])
                R2 = _kron_eye2(R, backend)
                mats = []
                for i, j, c in terms:
                    AR2 = _kron(Th, A[i] @ R + aug.Bu[i] @ S[j], backend)
                    mats.append(c * symmetric([[-(AR2 + AR2.T)], [V["P_sector"] + R2.T - mu * AR2,
                                                                   mu * (R2 + R2.T)]], backend))
                out.append(LMI(f"sector{name}", "<", sum(mats[1:], mats[0])))
        if reg.min_decay > 0:
            out.append(LMI("P_decay", ">", V["P_decay"]))
        if reg.max_radius is not None:
            out.append(LMI("X_radius", ">", V["X_radius"]))
        if reg.max_angle_deg is not None:
            out.append(LMI("P_sector", ">", V["P_sector"]))
        return out

    def gains(self, aug, values) -> Gains:
        R = values["R"]
        Rinv = np.linalg.inv(R)
        return Gains(K=[S @ Rinv for S in values["S"]], cond=float(np.linalg.cond(R)))

    def citations(self) -> list[str]:
        return [CITATIONS["T1"], CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"]]


def _kron(T: np.ndarray, M: Any, backend: str) -> Any:
    """T ⊗ M for a 2 × 2 numeric T and a matrix M of either back-end."""
    return block([[T[0, 0] * M, T[0, 1] * M], [T[1, 0] * M, T[1, 1] * M]], backend)


def _kron_eye2(M: Any, backend: str) -> Any:
    """I₂ ⊗ M."""
    return _kron(np.eye(2), M, backend)
