"""LMI synthesis: model-reference H∞ by Theorem 1 of [C] (corrected, sound
variants), non-PDC, quadratic PDC and LTI baselines; frozen-weight analysis."""

from .analysis import frozen_hinf
from .reference import DEFAULT_EFFORT_WEIGHT, AugmentedTS, ReferenceModel, model_reference
from .synthesis import CERTIFIES, CONDITIONS, MU_GRID, Design, DesignStatus, synthesize

__all__ = [
    "AugmentedTS", "CERTIFIES", "CONDITIONS", "DEFAULT_EFFORT_WEIGHT", "Design", "DesignStatus", "MU_GRID",
    "ReferenceModel", "frozen_hinf", "model_reference", "synthesize",
]
