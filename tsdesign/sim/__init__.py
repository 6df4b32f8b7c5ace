"""Integration and simulation."""

from .inputs import Constant, Pulses, Signal, Table
from .integrators import FIXED_STEP_METHODS
from .result import SimEvent, SimResult
from .simulate import simulate

__all__ = ["Constant", "FIXED_STEP_METHODS", "Pulses", "Signal", "SimEvent", "SimResult", "Table", "simulate"]
