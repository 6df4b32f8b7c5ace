"""LMI synthesis: model-reference H∞ by Theorem 1 of [C] (corrected, sound
variants), non-PDC, quadratic PDC and LTI baselines; frozen-weight analysis."""

from .analysis import frozen_hinf
from .gain_scheduling import GainSchedule, VertexBlend, gain_schedule, vertex_blend
from .reference import DEFAULT_EFFORT_WEIGHT, AugmentedTS, ReferenceModel, model_reference
from .sdp import SOLVER_NAME, TsdesignIPM
from .synthesis import CERTIFIES, CONDITIONS, MU_GRID, Design, DesignStatus, synthesize

__all__ = [
    "AugmentedTS", "CERTIFIES", "CONDITIONS", "DEFAULT_EFFORT_WEIGHT", "Design", "DesignStatus", "MU_GRID",
    "GainSchedule", "ReferenceModel", "SOLVER_NAME", "TsdesignIPM", "VertexBlend", "frozen_hinf", "gain_schedule",
    "model_reference", "synthesize", "vertex_blend",
]
