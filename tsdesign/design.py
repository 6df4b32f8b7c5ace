"""Run a recipe: plant → polytope → LMI → closed loop → report.

Each stage is a function of the recipe and the previous stages' results, so
scripts can stop after any of them (``tsdesign polytope`` stops after the
polytope).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .aircraft import load_aircraft
from .aircraft.a310_longitudinal import A310Longitudinal
from .aircraft.base import NonlinearModel
from .errors import ModelDefinitionError
from .polytope import (
    JacobianSampler,
    TPResult,
    TSModel,
    difference_quotient_qlpv,
    nearest_trim,
    sector_nonlinearity,
    tp_transform,
)
from .recipe import Recipe, load_recipe

__all__ = ["PolytopeStep", "build_plant", "build_polytope", "write_polytope_outputs"]


def build_plant(recipe: Recipe) -> NonlinearModel:
    """The recipe's nonlinear plant."""
    spec = recipe.plant
    aircraft = load_aircraft(spec.aircraft, overrides=spec.overrides or None)
    try:
        model = aircraft.model(**spec.options)
    except TypeError as exc:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'plant.options': {exc}") from None
    if spec.channel == "longitudinal":
        model = A310Longitudinal(model)
    return model


@dataclass
class PolytopeStep:
    """The polytope stage: the TS model and what produced it."""

    ts_model: TSModel
    plant: NonlinearModel
    tp: TPResult | None = None
    trim_family: Any = None
    equilibrium: Any = None  # the trim of a sector (deviation) model
    report: dict[str, Any] = field(default_factory=dict)
    wall_time_s: float = 0.0

    def summary(self) -> str:
        if self.tp is not None:
            return self.tp.summary()
        info = self.ts_model.info
        return (f"sector-nonlinearity model: {info['premises']} premises, {info['vertices']} vertices; "
                f"exactness max |A_TS - A(z)| = {info['exactness_max_abs']:.3g} "
                f"(relative {info['exactness_max_rel']:.3g}) at {info['exactness_points']} random points")


def build_polytope(recipe: Recipe, plant: NonlinearModel | None = None, *, progress: bool | None = None
                   ) -> PolytopeStep:
    """The TS polytope the recipe asks for."""
    t0 = time.perf_counter()
    plant = plant if plant is not None else build_plant(recipe)
    spec = recipe.polytope
    where = f"{recipe.path.name}: polytope"
    if spec.method == "tp":
        missing = [p for p in spec.params if p not in plant.state_names]
        if missing:
            raise ModelDefinitionError(f"{where}.domain: {missing} are not states of the plant {plant.state_names}")
        if not hasattr(plant, "trim_family"):
            raise ModelDefinitionError(f"{where}: method 'tp' needs a plant with trim_family (the F-16)")
        dom = dict(zip(spec.params, spec.domain, strict=True))
        for need in ("V", "h"):
            if need not in dom:
                raise ModelDefinitionError(f"{where}.domain must include {need} (the trim family is over V, h)")
        nv, nh = spec.trim_family
        fam = plant.trim_family(np.linspace(*dom["V"], nv), np.linspace(*dom["h"], nh))
        sampler = JacobianSampler(plant, spec.params, nearest_trim(fam), side=spec.jacobian_side)
        tp = tp_transform(sampler, dom, list(spec.grid), keep=list(spec.keep) if spec.keep else None, tol=spec.tol,
                          hull=spec.hull, scale=spec.scale, seed=spec.seed, progress=progress)
        step = PolytopeStep(tp.ts_model, plant, tp=tp, trim_family=fam, report=tp.as_dict())
    else:
        names = plant.state_names + plant.input_names
        box = dict(zip(spec.params, spec.deviation_box, strict=True))
        missing = [n for n in names if n not in box]
        if missing:
            raise ModelDefinitionError(f"{where}.deviation_box: missing {missing} (need every state and input of "
                                       f"{names})")
        tr = plant.trim(**spec.trim)
        q, bounds = difference_quotient_qlpv(plant, tr.x, tr.u, [box[n] for n in names], seed=spec.seed)
        ts = sector_nonlinearity(q, bounds, check_points=200, seed=spec.seed)
        step = PolytopeStep(ts, plant, equilibrium=tr, report=dict(ts.info))
    step.wall_time_s = time.perf_counter() - t0
    return step


def write_polytope_outputs(step: PolytopeStep, out: str | Path) -> dict[str, Path]:
    """Weights figure, the TS model (npz + JSON) and ``polytope.json``."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"model": step.ts_model.save(out / "ts_model")}
    if len(step.ts_model.modes) <= 8:
        fig = step.ts_model.plot_weights(out / "weights.png")
        plt.close(fig)
        paths["weights"] = out / "weights.png"
    (out / "polytope.json").write_text(json.dumps(step.report, indent=2, default=str))
    paths["report"] = out / "polytope.json"
    return paths


def load_and_build_polytope(path: str | Path, *, progress: bool | None = None) -> PolytopeStep:
    return build_polytope(load_recipe(path), progress=progress)
