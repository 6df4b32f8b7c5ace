"""Integration, simulation, the closed-loop runtime of [C] eq. (14), for one run or a batch."""

from .batch import BatchLoop, BatchPDCLaw, BatchRun, closed_loop_batch
from .closed_loop import IntegrationSettings, closed_loop
from .closed_loop_result import ClosedLoopResult, RunStatus
from .inputs import Constant, Pulses, Signal, Table
from .integrators import FIXED_STEP_METHODS
from .laws import GainScheduledLaw, PDCLaw, Schedule, ScheduledLaw, TrimOffsets
from .references import Command, RampSequence, StateReference, one_minus_cosine_gust, wind_step
from .result import SimEvent, SimResult
from .simulate import simulate

__all__ = ["BatchLoop", "BatchPDCLaw", "BatchRun", "ClosedLoopResult", "Command", "Constant", "FIXED_STEP_METHODS",
           "GainScheduledLaw", "IntegrationSettings", "PDCLaw", "Pulses", "RampSequence", "RunStatus", "StateReference",
           "Schedule", "ScheduledLaw", "Signal", "SimEvent", "SimResult", "Table", "TrimOffsets", "closed_loop",
           "closed_loop_batch", "one_minus_cosine_gust", "simulate", "wind_step"]
