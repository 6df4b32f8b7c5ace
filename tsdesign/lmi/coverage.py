"""Coverage of the dispersions: one law certified for several plants (docs/coverage.md).

``synthesize(aug, ..., coverage=[aug_1, ..., aug_K])`` imposes the condition's LMIs on the
nominal augmented system and again on every covered one, with **the same decision variables**
(one Lyapunov matrix or family, one set of gains F_j, N_j, one γ²).  The covered systems are
the same TS rules with the same weighting functions (the same premise grids and values) and other
vertex matrices: the A310 at the corners of the campaign's mass, c.g. and density box, say.

Why it is sound (eq. C-1 of docs/coverage.md).  Every condition's LMIs are affine in the plant
data (Ā_i, B̄_ui, B̄_wi⁰, C_z, D_zu) for fixed decision variables, and its relaxed double sum
is built from the same weights β(p) for every system.  Write a plant of the convex hull as
Σ_v θ_v (plant_v) with θ_v ≥ 0, Σθ_v = 1 (θ constant: a run's mass does not change during the
approach).  The LMIs of that plant are Σ_v θ_v (LMIs of plant_v) ≺ 0, so the certificate — the
bound γ and what the condition certifies (stability for time-varying β, the pole region, the
input and rate bounds, the H2 bound) — holds for every plant in the hull of the K + 1 systems,
under the one law u = u0 + Σβ_j(p)(K_j ξ + N_j r) that reads no θ.

What it does not cover.  A plant whose vertex matrices lie outside that hull: for a TP model the
covered vertices are the corners' sampled Jacobians projected on the nominal weighting functions
(:func:`tsdesign.stages.coverage_models`), and their projection residual is the part no
certificate covers (reported beside the nominal TP model's own residual); a quantity that
enters the equations non-affinely (1/m, ρ/m) is covered between the corners only as far as its
interpolation between them is affine (the test sweeps interior points and reports the gap).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .conditions.base import ConditionWrapper
from .reference import AugmentedTS

__all__ = ["CoveredCondition", "check_coverage", "scaled_by"]


def scaled_by(aug: AugmentedTS, t: np.ndarray) -> AugmentedTS:
    """``aug`` in the state coordinates ξ = T ξ_s of the diagonal T = diag(t)
    (:func:`tsdesign.lmi.problem.balanced` chooses t for the nominal system; the covered systems
    are written in the same coordinates, so that one X and one F_j mean the same law)."""
    d = 1.0 / t
    return replace(aug, A=aug.A * t[None, None, :] * d[None, :, None], Bu=aug.Bu * d[None, :, None],
                   Bw0=aug.Bw0 * d[None, :, None], Cz=aug.Cz * t[None, :])


def _same_weights(a, b) -> bool:
    """Whether two TS models have the same weighting functions (premises, grids and values)."""
    if len(a.modes) != len(b.modes) or tuple(a.premise_states or ()) != tuple(b.premise_states or ()):
        return False
    return all(ma.grid.shape == mb.grid.shape and ma.values.shape == mb.values.shape
               and np.array_equal(ma.grid, mb.grid) and np.array_equal(ma.values, mb.values)
               for ma, mb in zip(a.modes, b.modes, strict=True))


def check_coverage(aug: AugmentedTS, covers: Sequence[AugmentedTS], labels: Sequence[str] | None = None
                   ) -> tuple[list[AugmentedTS], list[str]]:
    """The covered systems and their labels, checked against the nominal ``aug`` (one line naming
    what differs, before any work): augmented systems of the same sizes, outputs and
    disturbance names, with finite data, and TS models with the same weighting functions."""
    covers = list(covers)
    if not covers:
        raise InvalidInput("coverage: give at least one covered augmented system (or none at all)")
    labels = [f"cover{k + 1}" for k in range(len(covers))] if labels is None else [str(s) for s in labels]
    if len(labels) != len(covers) or len(set(labels)) != len(labels):
        raise InvalidInput(f"coverage: {len(covers)} distinct labels expected, got {labels!r}")
    for lab, c in zip(labels, covers, strict=True):
        if not isinstance(c, AugmentedTS):
            raise InvalidInput(f"coverage[{lab}]: an AugmentedTS (model_reference's result) expected, "
                               f"got {type(c).__name__}")
        for key in ("A", "Bu", "Bw0", "Cz", "Dzu", "Er"):
            x, y = getattr(aug, key), getattr(c, key)
            if x.shape != y.shape:
                raise InvalidInput(f"coverage[{lab}]: {key} has shape {y.shape}, the nominal system's {x.shape}")
            if not np.all(np.isfinite(y)):
                raise InvalidInput(f"coverage[{lab}]: {key} has non-finite entries (NaN or inf)")
        if (c.n, c.n_m, c.n_y) != (aug.n, aug.n_m, aug.n_y) or c.output_names != aug.output_names \
                or c.disturbance_names != aug.disturbance_names:
            raise InvalidInput(f"coverage[{lab}]: the partition, outputs or disturbances differ from the nominal "
                               f"system's ({c.output_names} vs {aug.output_names})")
        if not _same_weights(aug.ts_model, c.ts_model):
            raise InvalidInput(f"coverage[{lab}]: its TS model's weighting functions differ from the nominal "
                               "model's; the law reads the nominal weights, so only vertex sets with the same "
                               "premises, grids and weighting functions can be covered")
    return covers, labels


class CoveredCondition(ConditionWrapper):
    """A condition imposed on the nominal system and on every covered one with the same variables
    (module docstring).  Everything but the LMIs and what it certifies is the base condition's."""

    def __init__(self, base: Any, covers: Sequence[AugmentedTS], labels: Sequence[str]):
        super().__init__(base)
        self.covers, self.labels = tuple(covers), tuple(labels)

    def __repr__(self) -> str:
        return f"CoveredCondition({self.base!r}, covers={list(self.labels)})"

    @property
    def certifies(self) -> str:
        return (f"{self.base.certifies}, for every plant in the convex hull of the nominal vertex set and "
                f"{len(self.covers)} covered one(s) with the same weighting functions")

    def lmis(self, aug: AugmentedTS, V: dict[str, Any], mu: Any, backend: str) -> list[Any]:
        """The base condition's LMIs on ``aug``, then on every covered system (named ``…@label``);
        the LMIs that read no plant data (the input and gain bounds) are stated once."""
        out = list(self.base.lmis(aug, V, mu, backend))
        plant_only = _without_plant_free(self.base)
        for lab, c in zip(self.labels, self.covers, strict=True):
            out += [replace(lmi, name=f"{lmi.name}@{lab}") for lmi in plant_only.lmis(c, V, mu, backend)]
        return out


def _without_plant_free(cond: Any) -> Any:
    """``cond`` without the LMIs that read no plant data (the input-amplitude and gain bounds)."""
    import copy

    out = copy.copy(cond)
    out.bounds = None
    out.gain_bound = None
    return out
