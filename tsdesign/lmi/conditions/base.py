"""The contract of an LMI design condition.

A condition owns its decision variables, states its LMIs **once** for two
back-ends (cvxpy expressions for the solver, numpy arrays for the independent
eigenvalue verification of :mod:`tsdesign.lmi.verification`), recovers the
gains from a solution, and says what it certifies and whom to cite.

Adding a condition: subclass :class:`Condition` in a new file of this package
and add one line to :data:`tsdesign.lmi.conditions.REGISTRY` (or pass an
instance to :func:`~tsdesign.lmi.synthesize` directly).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from ...errors import InvalidInput
from ..reference import AugmentedTS

__all__ = ["Condition", "ConditionWrapper", "Gains", "LMI", "PhiBound", "Sense", "Backend", "CITATIONS",
           "relaxation_pairs"]

Sense = Literal["<", ">", ">="]
"""``"<"``: imposed ⪯ −εI; ``">"``: ⪰ εI; ``">="``: ⪰ (ε/10)I (a sound tightening of ⪰ 0)."""
Backend = Literal["cvxpy", "affine", "factored", "numpy"]

CITATIONS = {
    "T1": "Campos et al., model-reference H-infinity fuzzy control of the F-16, Theorem 1, eqs. (1)-(7), "
          "corrected as derived in docs/theorem1.md",
    "phi": "Mozelli, Palhares & Avellar (2009), Information Sciences 179(8):1149-1162",
    "LI": "Rhee & Won (2006), Fuzzy Sets and Systems 157(9):1211-1228",
    "nonPDC": "Guerra & Vermeiren (2004), Automatica 40(5):823-829",
    "TW": "Tanaka & Wang (2001), Fuzzy Control Systems Design and Analysis, Wiley",
    "Tuan": "Tuan, Apkarian, Narikiyo & Yamamoto (2001), IEEE TFS 9(2):324-332",
    "BRL": "Boyd, El Ghaoui, Feron & Balakrishnan (1994), LMIs in System and Control Theory, SIAM",
}

RELAXATIONS = ("tanaka-wang", "tuan")


@dataclass(frozen=True)
class LMI:
    """One LMI: ``matrix`` (sense) 0, named as in the reports."""

    name: str
    sense: Sense
    matrix: Any


@dataclass(frozen=True)
class Gains:
    """Gains recovered from a solution (in the solver's coordinates).

    ``K[j]`` of the law u = Σβ_j K_j ξ; for a non-PDC law also ``F``, ``X``
    (u = F(β)X(β)⁻¹ξ); ``cond`` is the condition number of the matrix inverted
    to get them (R or X)."""

    K: list[np.ndarray]
    cond: float
    F: list[np.ndarray] | None = None
    X: list[np.ndarray] | None = None


def relaxation_pairs(r: int, relaxation: str) -> list[tuple[str, list[tuple[int, int, float]]]]:
    """(name, [(i, j, coefficient), ...]) of the double-sum relaxation:
    Tanaka & Wang (2001) Thm 2.2 (M_ii ≺ 0, M_ij + M_ji ≺ 0) or Tuan et al.
    (2001) Thm 2.2 (M_ii ≺ 0, 2/(r−1) M_ii + M_ij + M_ji ≺ 0)."""
    out = [(f"[{i + 1},{i + 1}]", [(i, i, 1.0)]) for i in range(r)]
    if relaxation == "tanaka-wang":
        out += [(f"[{i + 1},{j + 1}]+[{j + 1},{i + 1}]", [(i, j, 1.0), (j, i, 1.0)])
                for i in range(r) for j in range(i + 1, r)]
    elif relaxation == "tuan":
        c = 2.0 / (r - 1) if r > 1 else 0.0
        out += [(f"tuan[{i + 1},{j + 1}]", [(i, i, c), (i, j, 1.0), (j, i, 1.0)])
                for i in range(r) for j in range(r) if i != j]
    else:
        raise InvalidInput(f"relaxation must be one of {RELAXATIONS}, got {relaxation!r}")
    return out


class Condition(ABC):
    """An LMI synthesis condition for the augmented model-reference system.

    Parameters
    ----------
    relaxation : {"tanaka-wang", "tuan"}
        Relaxation of the double sum over rule pairs (i, j).
    phi : float or sequence of r floats, optional
        Bounds |β̇_k| ≤ φ_k (1/s) of the conditions with ``needs_phi``.

    Every condition has the decision variables ``delta`` (γ², minimised)
    and ``N`` (the feed-forward gains N_j); the rest are its own.
    """

    name: ClassVar[str]
    certifies: ClassVar[str]
    uses_mu: ClassVar[bool] = False      # Theorem 1's Finsler scalar μ
    needs_phi: ClassVar[bool] = False
    lift_min_rules: ClassVar[int] = 4    # from this many rules the φ term is a lifted variable

    def __init__(self, *, relaxation: str = "tanaka-wang", phi: float | Sequence[float] | None = None):
        if relaxation not in RELAXATIONS:
            raise InvalidInput(f"relaxation must be one of {RELAXATIONS}, got {relaxation!r}")
        self.relaxation = relaxation
        if self.needs_phi and phi is None:
            raise InvalidInput(f"condition {self.name!r} needs phi, the bounds |d beta_k/dt| <= phi_k (1/s)")
        self._phi = phi

    region: Any = None  # a PoleRegion set by with_region (None: no pole constraint)
    bounds: Any = None  # a ResolvedInputBounds set by with_input_bounds (None: no amplitude bound)
    gain_bound: Any = None  # a ResolvedGainBound set by with_gain_bound (None: no gain bound)
    h2: Any = None  # an H2Bound set by with_h2_bound (None: no H2 bound)
    supports_sector: ClassVar[bool] = False
    supports_h2: ClassVar[bool] = False  # one Lyapunov matrix X and gains F_j X^-1 (tsdesign.lmi.h2)
    direct_assembly: ClassVar[bool] = False  # lmis() works on Affine leaves (tsdesign.lmi.direct)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(relaxation={self.relaxation!r}, phi={self._phi!r}, region={self.region!r}, "
                f"bounds={'set' if self.bounds is not None else None})")

    def with_region(self, region: Any) -> Condition:
        """A copy of this condition with the pole-region LMIs of
        :mod:`tsdesign.lmi.regions` added (None or an inactive region: unchanged)."""
        import copy

        if region is None or not region.active:
            return self
        if region.max_angle_deg is not None and not self.supports_sector:
            raise InvalidInput(f"condition {self.name!r}: the damping sector (max_angle_deg) is not written for this "
                             "condition; use min_decay / max_radius here")
        out = copy.copy(self)
        out.region = region
        return out

    def region_lmis(self, aug: AugmentedTS, V: dict[str, Any], mu: Any, backend: Backend) -> list[LMI]:
        """The pole-region LMIs (none without a region)."""
        if self.region is None:
            return []
        raise InvalidInput(f"condition {self.name!r} does not implement pole-region constraints")

    def with_input_bounds(self, bounds: Any) -> Condition:
        """A copy with the input-amplitude LMIs of :mod:`tsdesign.lmi.input_bounds`
        (``bounds``: a ResolvedInputBounds in the coordinates the problem is solved in)."""
        import copy

        if bounds is None:
            return self
        out = copy.copy(self)
        out.bounds = bounds
        return out

    def bound_matrices(self, V: dict[str, Any]) -> tuple[list[Any], list[Any], Any]:
        """(Lyapunov matrices, gain numerators, R or None) the amplitude LMIs are written in."""
        raise InvalidInput(f"condition {self.name!r} does not implement input-amplitude bounds")

    def input_bound_lmis(self, V: dict[str, Any], backend: Backend) -> list[LMI]:
        """Containment of the initial box and |u_k| ≤ ū_k on {V ≤ 1} (none without bounds)."""
        if self.bounds is None:
            return []
        lyap, gain, R = self.bound_matrices(V)
        return [LMI(name, ">", M) for name, M in self.bounds.lmis(lyap, gain, backend, theorem1_R=R,
                                                                 level=V.get("level"), inv_level=V.get("inv_level"))]

    def with_gain_bound(self, bound: Any) -> Condition:
        """A copy with the gain-bound LMIs of :mod:`tsdesign.lmi.gain_bounds` (``bound``: a
        ResolvedGainBound in the coordinates the problem is solved in)."""
        import copy

        if bound is None:
            return self
        out = copy.copy(self)
        out.gain_bound = bound
        return out

    def gain_factors(self, V: dict[str, Any]) -> list[tuple[Any, Any]]:
        """(R_j, S_j) with the vertex gains K_j = S_j R_j⁻¹ (in the solved coordinates)."""
        raise InvalidInput(f"condition {self.name!r} does not implement gain bounds")

    def gain_bound_lmis(self, V: dict[str, Any], backend: Backend) -> list[LMI]:
        """One LMI per vertex gain bounding ‖D_u K_j D_ξ‖₂ (none without a bound)."""
        if self.gain_bound is None:
            return []
        return [LMI(f"gain[{j + 1}]", ">", self.gain_bound.lmi(R, S, backend))
                for j, (R, S) in enumerate(self.gain_factors(V))]

    def with_h2_bound(self, bound: Any) -> Condition:
        """A copy with the H2 LMIs of :mod:`tsdesign.lmi.h2` (``bound``: an H2Bound), solved by the
        cvxpy assembly (the direct one does not build them)."""
        import copy

        if bound is None:
            return self
        if not self.supports_h2:
            raise InvalidInput(f"h2_bound is available with the conditions of one Lyapunov matrix "
                               f"('quadratic', 'lti'), not {self.name!r}")
        out = copy.copy(self)
        out.h2 = bound
        out.direct_assembly = False
        return out

    # -- set-up --------------------------------------------------------------------
    def phi_vector(self, r: int) -> np.ndarray | None:
        """φ broadcast to the r rules (None for conditions without φ)."""
        if not self.needs_phi:
            return None
        phi = np.broadcast_to(np.asarray(self._phi, dtype=float), (r,)).copy()
        if np.any(phi < 0) or not np.all(np.isfinite(phi)):
            raise InvalidInput(f"phi must be finite and >= 0, got {phi}")
        return phi

    def check(self, aug: AugmentedTS) -> None:  # noqa: B027 - optional hook
        """Raise ValueError (with the reason) when the condition does not
        apply to ``aug``; called before any variable is built."""

    def lifted(self, aug: AugmentedTS) -> bool:
        """Whether the membership-derivative term is its own (equality-tied) variable."""
        return self.needs_phi and aug.r >= self.lift_min_rules

    def citations(self) -> list[str]:
        return []

    @property
    def relaxation_used(self) -> str | None:
        """The relaxation reported in the Design (None where it does not apply)."""
        return self.relaxation

    # -- the optimisation problem --------------------------------------------------
    @abstractmethod
    def variables(self, aug: AugmentedTS) -> dict[str, Any]:
        """The cvxpy decision variables, including ``delta`` and ``N``."""

    @abstractmethod
    def lmis(self, aug: AugmentedTS, V: dict[str, Any], mu: Any, backend: Backend) -> list[LMI]:
        """Every LMI, from the variables ``V`` (cvxpy) or their values (numpy)."""

    def equalities(self, aug: AugmentedTS, V: dict[str, Any]) -> list[Any]:
        """cvxpy equality constraints tying lifted variables (none by default)."""
        return []

    @abstractmethod
    def gains(self, aug: AugmentedTS, values: dict[str, Any]) -> Gains:
        """The control law's gains from a solution's values."""

    # -- shared helpers ------------------------------------------------------------
    def _common_variables(self, aug: AugmentedTS) -> dict[str, Any]:
        """δ, N_j and, with input bounds, the level ρ and 1/ρ as cvxpy Parameters."""
        import cvxpy as cp

        V = {"delta": cp.Variable(nonneg=True, name="delta"),
             "N": [cp.Variable((aug.m, aug.n_r), name=f"N{j}") for j in range(aug.r)]}
        if self.bounds is not None:
            V["level"] = cp.Parameter(pos=True, name="level", value=self.bounds.level)
            V["inv_level"] = cp.Parameter(pos=True, name="inv_level", value=1.0 / self.bounds.level)
        return V

    @staticmethod
    def _phi_term(phi: np.ndarray, P: Sequence[Any], X: Any) -> Any:
        """Σ_k φ_k (P_k + X), the membership-derivative bound of Mozelli et al. (2009)."""
        return sum(float(phi[k]) * (P[k] + X) for k in range(len(phi)))


class PhiBound:
    """The membership-derivative bound Σ_k φ_k (M_k + Z) shared by T1-phi
    (M = P̃, Z = X) and nonPDC-phi (M = X, Z = Y), lifted to its own variable
    ``Dphi`` (tied by an equality) from ``lift_min_rules`` rules on: then each
    LMI touches one symmetric matrix instead of all r rule matrices, which cuts
    the interior-point solver's Schur complement by ~(r n²/2)² per block."""

    rule_key: ClassVar[str]   # the rule matrices M_k in the variables
    free_key: ClassVar[str]   # the free symmetric Z

    def phi_variables(self, aug: AugmentedTS) -> dict[str, Any]:
        import cvxpy as cp

        na = aug.n_a
        V = {self.rule_key: [cp.Variable((na, na), symmetric=True, name=f"{self.rule_key.rstrip('s')}{k}")
                               for k in range(aug.r)],
             self.free_key: cp.Variable((na, na), symmetric=True, name=self.free_key)}
        if self.lifted(aug):
            V["Dphi"] = cp.Variable((na, na), symmetric=True, name="Dphi")
        return V

    def derivative_term(self, aug: AugmentedTS, V: dict[str, Any], backend: str) -> Any:
        if backend != "numpy" and "Dphi" in V:
            return V["Dphi"]
        return self._phi_term(self.phi_vector(aug.r), V[self.rule_key], V[self.free_key])

    def equalities(self, aug: AugmentedTS, V: dict[str, Any]) -> list[Any]:
        if "Dphi" not in V:
            return []
        return [V["Dphi"] == self._phi_term(self.phi_vector(aug.r), V[self.rule_key], V[self.free_key])]

    def bound_positivity(self, aug: AugmentedTS, V: dict[str, Any], label: str) -> list[LMI]:
        """M_k + Z ⪰ 0 (the condition under which the bound holds)."""
        return [LMI(f"{label}[{k + 1}]+{self.free_key[0]}", ">=", V[self.rule_key][k] + V[self.free_key])
                for k in range(aug.r)]


class ConditionWrapper:
    """A condition built on another (``base``): whatever it does not define is the base's, and its
    ``with_*`` copies wrap the base's copies (tsdesign.lmi.coverage, tsdesign.lmi.frequency_weights)."""

    def __init__(self, base: Any):
        self.base = base

    def __getattr__(self, name: str) -> Any:
        if name == "base" or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.base, name)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.base!r})"

    def _rewrap(self, base: Any) -> ConditionWrapper:
        import copy

        out = copy.copy(self)
        out.base = base
        return out

    def with_region(self, region: Any) -> ConditionWrapper:
        return self._rewrap(self.base.with_region(region))

    def with_input_bounds(self, bounds: Any) -> ConditionWrapper:
        return self._rewrap(self.base.with_input_bounds(bounds))

    def with_gain_bound(self, bound: Any) -> ConditionWrapper:
        return self._rewrap(self.base.with_gain_bound(bound))

    def with_h2_bound(self, bound: Any) -> ConditionWrapper:
        return self._rewrap(self.base.with_h2_bound(bound))
