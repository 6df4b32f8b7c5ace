"""The A310 landing task: dispersions and requirements of the CALC benchmark,
glide-path and flare guidance, one landing on the nonlinear model, Monte
Carlo campaigns on Dask, risk estimates with Clopper–Pearson intervals."""

from .benchmark import DISPERSIONS, REQUIREMENTS, Requirement, draw_runs, nominal
from .flight import AutolandDesign, LandingSettings, fly_landing
from .guidance import GlidePath

__all__ = ["AutolandDesign", "DISPERSIONS", "GlidePath", "LandingSettings", "REQUIREMENTS", "Requirement",
           "draw_runs", "fly_landing", "nominal"]
