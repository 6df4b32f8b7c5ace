"""Shaped frequency weights on the commands: a high-pass weight with a state of its own in z
(docs/frequency_weights.md).

``synthesize(aug, ..., command_weights=[CommandWeight("de", gain=k, corner_rad_s=ω)])`` adds to
the performance output, for each weighted input u_c, the output of

    W(s) = k s / (s + ω):   ẋ_w = −ω x_w + u_c,   z_w = k (u_c − ω x_w)          (eq. W-1)

so γ bounds the frozen loop's gain from [r; w] to [z; z_w]: above ω a command's response is
weighted by k, below it by k s/ω — the weight the benchmark's "little actuator activity above
2 Hz" asks for (ω = 2π·2 rad/s).  The filter states x_w are appended to ξ (eq. W-2:
Ā_e = [[Ā, 0], [0, −ωI]], B̄_ue = [[B̄_u], [S]], C_ze = [[C_z, 0], [0, −kωI]],
D_zue = [[D_zu], [kS]], S selecting the weighted inputs).

**The law does not read the weight's states.**  A state-feedback law on ξ_e would have to run
the filters; instead the dual conditions' variables are structured (eq. W-3):
X = diag(X_ξ, X_w) and F_j = [F_ξj, 0], so K_j = F_j X⁻¹ = [F_ξj X_ξ⁻¹, 0] — the weight states'
columns are exactly zero and the law is the plain PDC law on ξ.  Every LMI of the condition is
then imposed on the weighted system with these variables, so the certificate is the condition's
own (a common quadratic Lyapunov function ξ_eᵀX⁻¹ξ_e for time-varying weights), for the loop
with the filters as pure performance weights.  The structure is a restriction (X block-diagonal),
so γ can be above what a law reading x_w would reach.

Only the conditions of one explicit Lyapunov matrix X (``quadratic``, ``lti``), continuous-time,
without input, gain or H2 bounds and coverage (refused, one line).  A pole region applies to the
law's movable poles as without weights: the filters' block, whose poles −ω no law moves, is
replaced by an interior point of the region like the reference model's
(:func:`tsdesign.lmi.regions.movable_A`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .conditions.base import ConditionWrapper
from .reference import AugmentedTS

__all__ = ["CommandWeight", "StructuredWeights", "weighted_system"]

WEIGHTED_CONDITIONS = ("quadratic", "lti")


@dataclass(frozen=True)
class CommandWeight:
    """W(s) = gain · s / (s + corner_rad_s) on the command of the TS model's input ``input``
    (eq. W-1): ``gain`` in z per unit of the command (SI), ``corner_rad_s`` > 0."""

    input: str
    gain: float
    corner_rad_s: float

    def __post_init__(self) -> None:
        for name in ("gain", "corner_rad_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise InvalidInput(f"CommandWeight {self.input!r}: {name} must be a number > 0, got {v!r}")

    def as_dict(self) -> dict[str, Any]:
        return {"input": self.input, "gain": float(self.gain), "corner_rad_s": float(self.corner_rad_s),
                "transfer": f"{self.gain:g} s / (s + {self.corner_rad_s:g})"}


def weighted_system(aug: AugmentedTS, weights: Sequence[CommandWeight]) -> AugmentedTS:
    """``aug`` with the filters of eq. W-1 appended to its state and output (eq. W-2);
    ``info["command_weights"]`` holds the weights and the number of appended states."""
    weights = list(weights)
    names = list(aug.ts_model.input_names)
    seen = set()
    for w in weights:
        if not isinstance(w, CommandWeight):
            raise InvalidInput(f"command_weights: CommandWeight entries expected, got {type(w).__name__}")
        if w.input not in names:
            raise InvalidInput(f"command_weights: input {w.input!r} is not an input of the TS model {names}")
        if w.input in seen:
            raise InvalidInput(f"command_weights: input {w.input!r} is weighted twice")
        seen.add(w.input)
    if not weights:
        raise InvalidInput("command_weights: give at least one CommandWeight (or none at all)")
    r, na, m, nz = aug.r, aug.n_a, aug.m, aug.n_z
    q = len(weights)
    S = np.zeros((q, m))
    for k, w in enumerate(weights):
        S[k, names.index(w.input)] = 1.0
    om = np.array([w.corner_rad_s for w in weights])
    gk = np.array([w.gain for w in weights])
    A = np.zeros((r, na + q, na + q))
    A[:, :na, :na] = aug.A
    A[:, na:, na:] = -np.diag(om)
    Bu = np.concatenate([aug.Bu, np.repeat(S[None], r, axis=0)], axis=1)
    Bw0 = np.concatenate([aug.Bw0, np.zeros((r, q, aug.n_wa))], axis=1)
    Cz = np.zeros((nz + q, na + q))
    Cz[:nz, :na] = aug.Cz
    Cz[nz:, na:] = -np.diag(gk * om)
    Dzu = np.concatenate([aug.Dzu, gk[:, None] * S], axis=0)
    info = {**aug.info, "command_weights": {"weights": [w.as_dict() for w in weights], "states": q}}
    return replace(aug, A=A, Bu=Bu, Bw0=Bw0, Cz=Cz, Dzu=Dzu, info=info)


class StructuredWeights(ConditionWrapper):
    """A dual condition whose X and F_j are structured so the law does not read the last ``q``
    states of ξ_e (eq. W-3); everything else is the base condition's."""

    def __init__(self, base: Any, q: int):
        if getattr(base, "name", None) not in WEIGHTED_CONDITIONS or getattr(base, "sampled", False):
            raise InvalidInput(f"command_weights are available with the continuous conditions "
                               f"{WEIGHTED_CONDITIONS}, not {getattr(base, 'name', base)!r}")
        for attr, what in (("bounds", "input_bounds"), ("gain_bound", "gain_bound"), ("h2", "h2_bound")):
            if getattr(base, attr, None) is not None:
                raise InvalidInput(f"command_weights cannot be combined with {what} (not written for the "
                                   "structured variables)")
        super().__init__(base)
        self.q = int(q)
        self.direct_assembly = False  # the structured X is a cvxpy expression (the cvxpy assembly)

    @property
    def certifies(self) -> str:
        return (f"{self.base.certifies}, with the command weights' filters in the performance output "
                "(the law does not read their states)")

    def variables(self, aug: AugmentedTS) -> dict[str, Any]:
        import cvxpy as cp

        V = self.base.variables(aug)
        n1, q, m = aug.n_a - self.q, self.q, aug.m
        X1 = cp.Variable((n1, n1), symmetric=True, name="X_xi")
        X2 = cp.Variable((q, q), symmetric=True, name="X_w")
        X = cp.bmat([[X1, np.zeros((n1, q))], [np.zeros((q, n1)), X2]])
        V["Xs"] = [X] * aug.r
        V["Fs"] = [cp.hstack([cp.Variable((m, n1), name=f"F{j}"), np.zeros((m, q))]) for j in range(aug.r)]
        return V
