"""tsdesign: Takagi-Sugeno fuzzy modelling and LMI-based flight-control design."""

from .aircraft import Aircraft, NonlinearModel, Trim, load_aircraft
from .errors import (
    InfeasibleDesign,
    ModelDefinitionError,
    OutOfValidityDomain,
    SimulationError,
    SolverFailed,
    TrimError,
    TsdesignError,
)
from .fuzzy import FuzzyAircraftModel, fuzzy_model
from .sim import SimResult, simulate

__version__ = "0.1.0"

__all__ = [
    "Aircraft",
    "NonlinearModel",
    "Trim",
    "load_aircraft",
    "FuzzyAircraftModel",
    "fuzzy_model",
    "SimResult",
    "simulate",
    "TsdesignError",
    "ModelDefinitionError",
    "OutOfValidityDomain",
    "TrimError",
    "SimulationError",
    "InfeasibleDesign",
    "SolverFailed",
    "__version__",
]
