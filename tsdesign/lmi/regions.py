"""Pole-region (D-stability) constraints on the closed loop.

``PoleRegion(min_decay, max_radius, max_angle_deg)`` is the intersection of
the half-plane Re λ ≤ −min_decay, the disk |λ| ≤ max_radius and the sector of
half-angle max_angle_deg about the negative real axis (minimum damping
ζ = cos(angle)); Chilali & Gahinet (1996).

**Which modes.** The closed loop of ξ = [x; x_m; e_i] is block-triangular:
ẋ_m = A_m x_m + B_m r does not see x, e_i or u, so the reference model's
poles are closed-loop poles whatever the gains.  The region applies to the
others, the modes feedback can move: the LMIs are written for Ā'_i, which is
Ā_i with its A_m block replaced by −c·I, c a point inside the region — the
spectrum of Ā'_i + B̄_ui K is eig(the (x, e_i) loop) ∪ {−c}, so Ā'-D-stability
is exactly D-stability of the feedback-movable modes.

**The LMIs** (per rule pair, relaxed like the H∞ LMIs; AX = Ā'_i X_j + B̄_ui F_j
for the dual conditions, AR = Ā'_i R + B̄_ui S_j for Theorem 1's variables):

* decay, dual: He(AX) + 2αX_j ≺ 0; Theorem 1: the stability blocks of Θ with
  AR → AR + αR (the Finsler form of (A_cl + αI) Hurwitz) with its own P̃_α ≻ 0;
* disk |λ| < ρ, dual: [[−ρX_j, AX], [AXᵀ, −ρX_j]] ≺ 0; Theorem 1:
  [[−ρX_ρ, AR], [ARᵀ, ρ(He(R) + X_ρ)]] ≺ 0, X_ρ ≻ 0 (the discrete-time
  extended LMI of de Oliveira, Bernussou & Geromel 1999 for A_cl/ρ, slack −R);
* sector, dual: [[sinθ He(AX), cosθ(AX − AXᵀ)], [cosθ(AXᵀ − AX), sinθ He(AX)]] ≺ 0; Theorem 1:
  the poles of A_cl are in the sector exactly when Θ ⊗ A_cl is Hurwitz, Θ = [[sinθ, cosθ],
  [−cosθ, sinθ]] (its eigenvalues are λ(sinθ ± j cosθ)), and Θ ⊗ A_cl = Θ ⊗ A + (Θ ⊗ B)(I₂ ⊗ K),
  so the decay's Finsler form is written for it with the slack I₂ ⊗ R, the numerator
  Θ ⊗ (Ā'_i R + B̄_ui S_j) and its own P̃_θ ≻ 0 (2n_a × 2n_a) — linear in (R, S_j, P̃_θ).

**What is certified:** with one Lyapunov matrix (T1-Q, quadratic) every
frozen weight vector β gives closed-loop poles in the region; with
rule-dependent matrices (T1-phi, nonPDC-phi) the double sum still certifies
every frozen β (the LMIs are affine in the rule matrices and Σβ = 1).  Poles
of a frozen loop say nothing about time-varying weights; the H∞ certificate
keeps its own meaning.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInput

__all__ = ["PoleRegion"]


@dataclass(frozen=True)
class PoleRegion:
    """Re λ ≤ −min_decay, |λ| ≤ max_radius, |arg(−λ)| ≤ max_angle_deg (module docstring).

    Parameters
    ----------
    min_decay : float
        α ≥ 0 in rad/s.
    max_radius : float, optional
        ρ > α in rad/s (a bandwidth bound: e.g. below the fastest actuator's lag).
    max_angle_deg : float, optional
        θ in (0, 90) degrees from the negative real axis (ζ_min = cos θ).
    """

    min_decay: float = 0.0
    max_radius: float | None = None
    max_angle_deg: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_decay) and self.min_decay >= 0):
            raise InvalidInput(f"PoleRegion.min_decay must be >= 0 rad/s, got {self.min_decay}")
        if self.max_radius is not None and not (math.isfinite(self.max_radius) and self.max_radius > self.min_decay):
            raise InvalidInput(f"PoleRegion.max_radius must be a number of rad/s above min_decay "
                             f"({self.min_decay}), got {self.max_radius}")
        if self.max_angle_deg is not None and not 0 < self.max_angle_deg < 90:
            raise InvalidInput(f"PoleRegion.max_angle_deg must be in (0, 90) degrees, got {self.max_angle_deg}")

    @property
    def active(self) -> bool:
        return self.min_decay > 0 or self.max_radius is not None or self.max_angle_deg is not None

    def inner_point(self) -> float:
        """c > 0 with −c inside the region (stands in for the reference model's poles)."""
        lo = max(self.min_decay, 1e-3)
        hi = self.max_radius if self.max_radius is not None else 10.0 * lo + 1.0
        return 0.5 * (lo + hi) if self.max_radius is not None else lo + 1.0

    def contains(self, lam: np.ndarray, *, tol: float = 1e-9) -> np.ndarray:
        """Whether each eigenvalue lies in the region (with a relative tolerance)."""
        lam = np.asarray(lam, dtype=complex)
        ok = lam.real <= -self.min_decay + tol * max(1.0, self.min_decay)
        if self.max_radius is not None:
            ok &= np.abs(lam) <= self.max_radius * (1 + tol)
        if self.max_angle_deg is not None:
            th = math.radians(self.max_angle_deg)
            ok &= np.abs(lam.imag) * math.cos(th) <= -lam.real * math.sin(th) + tol * np.abs(lam)
        return ok

    def as_dict(self) -> dict[str, Any]:
        return {"min_decay_rad_s": self.min_decay, "max_radius_rad_s": self.max_radius,
                "max_angle_deg": self.max_angle_deg}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PoleRegion:
        return cls(d.get("min_decay_rad_s", 0.0), d.get("max_radius_rad_s"), d.get("max_angle_deg"))

    def __repr__(self) -> str:
        return "PoleRegion(" + ", ".join(f"{k}={v}" for k, v in asdict(self).items() if v is not None) + ")"


def movable_A(aug, region: PoleRegion) -> np.ndarray:
    """Ā'_i: the A_m block of every Ā_i replaced by −c I (module docstring), and so the block of
    the command weights' filters when ``aug`` carries them (their poles −ω are fixed whatever the
    law, which does not read them: :mod:`tsdesign.lmi.frequency_weights`)."""
    A = np.array(aug.A, dtype=float, copy=True)
    n, nm = aug.n, aug.n_m
    A[:, n:n + nm, n:n + nm] = -region.inner_point() * np.eye(nm)
    q = int(((aug.info or {}).get("command_weights") or {}).get("states", 0))
    if q:
        A[:, -q:, -q:] = -region.inner_point() * np.eye(q)
    return A
