"""Integration, simulation, the closed-loop runtime of [C] eq. (14)."""

from .closed_loop import ClosedLoopResult, GainScheduledLaw, PDCLaw, Schedule, TrimOffsets, closed_loop
from .inputs import Constant, Pulses, Signal, Table
from .integrators import FIXED_STEP_METHODS
from .references import Command, RampSequence, one_minus_cosine_gust, wind_step
from .result import SimEvent, SimResult
from .simulate import simulate

__all__ = ["ClosedLoopResult", "Command", "Constant", "FIXED_STEP_METHODS", "GainScheduledLaw", "PDCLaw", "Pulses",
           "RampSequence", "Schedule", "Signal", "SimEvent", "SimResult", "Table", "TrimOffsets", "closed_loop",
           "one_minus_cosine_gust", "simulate", "wind_step"]
