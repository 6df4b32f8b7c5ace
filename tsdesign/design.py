"""Run a recipe: plant → polytope → LMI → closed loop → report (``tsdesign design``,
``tsdesign compare``), or fly a saved controller on its recipe (``tsdesign simulate``).

The stages are :mod:`tsdesign.stages` (each a function of the recipe and the
previous stages' typed results), the files :mod:`tsdesign.design_outputs`;
:func:`run_design` runs them in order, checking everything it can before the
expensive work.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._outputs import check_destination, output_folder
from .aircraft.base import Trim
from .errors import InvalidInput, ModelDefinitionError
from .polytope import TSModel
from .polytope.actuators import POSITION_SUFFIX
from .recipe import Recipe, load_recipe
from .stages import (
    ComparisonStep,
    PolytopeStep,
    SynthesisStep,
    check_before_work,
    check_flight_cost,
    check_time_scale,
    compare_laws,
    design_polytope,
    fly_recipe,
    initial_trim,
    law_offsets,
    plant_offsets,
    recipe_estimator,
    synthesis_step,
    trim_family_of,
)

__all__ = ["DesignRun", "SavedFlight", "fly_saved", "run_design", "saved_law", "simulate_saved"]


@dataclass
class DesignRun:
    """Everything ``tsdesign design`` produces: the stages' results, the flights and where they were written."""

    recipe: Recipe
    polytope: PolytopeStep
    synthesis: SynthesisStep
    comparison: ComparisonStep
    runs: dict[str, dict[str, Any]]
    timings: dict[str, float]
    trim: Any = None
    paths: dict[str, Path] = field(default_factory=dict)
    estimator: Any = None  # [controller] observer's Estimator (stages.recipe_estimator), designed once

    @property
    def design(self):
        """The recipe's own Design."""
        return self.synthesis.design

    @property
    def aug(self):
        """The augmented TS model it was designed on."""
        return self.synthesis.augmented

    @property
    def baselines(self) -> dict[str, Any]:
        return self.comparison.baselines

    def results(self) -> dict[str, Any]:
        return {
            "recipe": self.recipe.name, "recipe_file": str(self.recipe.path),
            "design": self.design.as_dict(),
            "polytope": {k: v for k, v in self.polytope.report.items() if k not in ("singular_values",)},
            "manoeuvres": {man: {law: res.metrics() for law, res in laws.items()} for man, laws in self.runs.items()},
            "baselines": self.baselines, "timings_s": self.timings,
        }


def run_design(recipe_path: str | Path, out: str | Path, *, compare: bool = False, progress: bool | None = None,
               t_final_scale: float = 1.0, workers: int = 1) -> DesignRun:
    """plant → polytope → LMI → closed loop → report, writing into ``out``:
    ``report.html``, ``results.json``, ``controller.npz/.json``,
    ``controller.mat``, ``ts_model.npz/.json``, ``weights.png``.

    ``compare`` adds the recipe's [baselines] (gain scheduling, vertex
    blend, other conditions) flown on the same manoeuvres.  ``workers``
    processes run the extra designs and the flights (independent tasks;
    the results do not depend on it; a script using workers > 1 keeps its
    work under ``if __name__ == "__main__":``, see :mod:`tsdesign.parallel`)."""
    from .design_outputs import write_design
    from .stages import input_bounds_for, recipe_weights

    final = check_destination(out)
    check_time_scale(t_final_scale)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    recipe = load_recipe(recipe_path)
    rs = recipe.require("reference")
    plant0, ss, _ = check_before_work(recipe, rs)
    check_flight_cost(recipe, plant0, t_final_scale)
    recipe.require("lmi")  # (a recipe without [lmi]: one line before the polytope)
    step = design_polytope(recipe, progress=progress)
    timings["polytope"] = time.perf_counter() - t0
    estimator = recipe_estimator(recipe, step.ts_model, step.plant)  # [controller] observer, before any LMI
    for v in recipe.baselines.variants:  # the variants' bounds and weights checked before any LMI
        input_bounds_for(v.input_bounds, step.ts_model, len(rs.A_m), rs.outputs, step.plant, recipe.path.name)
        recipe_weights(recipe, step, v, "baselines.variants")
    synth = synthesis_step(recipe, step, progress=progress, estimator=estimator)
    timings.update(synth.timings)
    trim = initial_trim(step.plant, ss)
    laws = compare_laws(recipe, step, synth, trim, compare=compare, workers=workers, progress=progress)
    if compare:
        timings["baselines"] = laws.wall_time_s
    t1 = time.perf_counter()
    runs = fly_recipe(recipe, step, synth.reference_model, laws.laws, trim=trim, progress=progress,
                      t_final_scale=t_final_scale, workers=workers, estimator=estimator)
    timings["closed_loop"] = time.perf_counter() - t1
    run = DesignRun(recipe, step, synth, laws, runs, timings, trim=trim, estimator=estimator)
    with output_folder(final) as tmp:  # complete or not at all (tsdesign/_outputs.py)
        paths = write_design(tmp, run, compare=compare, timings=timings, t0=t0)
    run.paths = {k: final / Path(p).relative_to(tmp) for k, p in paths.items()}
    return run


def saved_law(folder: str | Path, name: str):
    """The law ``name`` of a comparison's folder, by its ``controllers/index.json`` (exact name →
    file and kind, as :func:`~tsdesign.design_outputs.write_design` wrote them): a Design, a
    GainSchedule or a VertexBlend.  A name the index does not hold is refused with the names it
    does; a folder without an index (written before laws were indexed, when two names could share
    a file) is refused rather than guessed at."""
    from ._files import read_json
    from .design_outputs import LAW_INDEX_FORMAT
    from .lmi import Design, GainSchedule, VertexBlend

    folder = Path(folder)
    index_file = folder / "controllers" / "index.json"
    if not index_file.is_file():
        raise ModelDefinitionError(f"controller folder {folder}: no controllers/index.json, so no law can be found "
                                   f"by name (re-create the folder with `tsdesign compare --out`)")
    index = read_json(index_file)
    entries = index.get("laws")
    if index.get("format") != LAW_INDEX_FORMAT or not isinstance(entries, list) or not all(
            isinstance(e, dict) and {"name", "file", "kind"} <= set(e) for e in entries):
        raise ModelDefinitionError(f"{index_file}: not a tsdesign law index (re-create the folder with "
                                   f"`tsdesign compare --out`)")
    found = [e for e in entries if e["name"] == name]
    if not found:
        raise ModelDefinitionError(f"controller folder {folder}: no saved law {name!r}; saved laws: "
                                   f"{[e['name'] for e in entries]}")
    entry = found[0]
    loader = {"design": Design.load, "gain schedule": GainSchedule.load, "vertex blend": VertexBlend.load}
    if entry["kind"] not in loader or Path(entry["file"]).name != entry["file"]:
        raise ModelDefinitionError(f"{index_file}: law {name!r} has kind {entry['kind']!r} and file "
                                   f"{entry['file']!r}; allowed kinds {sorted(loader)}, a file inside controllers/")
    return loader[entry["kind"]](folder / "controllers" / entry["file"])


@dataclass
class SavedFlight:
    """What :func:`fly_saved` flew: the runs (manoeuvre -> {law -> ClosedLoopResult}), the law's
    name, its Design (None for a gain schedule or a vertex blend: no common certificate), the TS
    model, the recipe and the trim it started from."""

    runs: dict[str, dict[str, Any]]
    law: str
    design: Any
    ts_model: TSModel
    recipe: Recipe
    trim: Any
    timings: dict[str, float] = field(default_factory=dict)


def simulate_saved(recipe_path: str | Path, folder: str | Path, *, progress: bool | None = None,
                   t_final_scale: float = 1.0, law: str | None = None) -> dict[str, dict[str, Any]]:
    """The runs of :func:`fly_saved` (manoeuvre -> {law -> ClosedLoopResult})."""
    return fly_saved(recipe_path, folder, progress=progress, t_final_scale=t_final_scale, law=law).runs


def check_controller_folder(folder: Path, written_by: str) -> None:
    """A saved controller folder has its design and its TS model (or one line naming what is missing)."""
    missing = [f for f in ("controller.npz", "controller.json", "ts_model.npz", "ts_model.json")
               if not (folder / f).is_file()]
    if missing:
        raise InvalidInput(f"controller folder {folder}: missing {missing} (written by {written_by})")


def fly_saved(recipe_path: str | Path, folder: str | Path, *, progress: bool | None = None,
              t_final_scale: float = 1.0, law: str | None = None, input_gains: dict[str, float] | None = None,
              input_delay_s: float | None = None) -> SavedFlight:
    """Fly a saved controller (``controller.npz/.json`` and ``ts_model.npz/.json``
    in ``folder``, as :func:`run_design` writes them) on the recipe's manoeuvres;
    ``law`` names one of a comparison's other laws (:func:`saved_law`); ``input_gains``
    (input -> factor) scales the law's feedback on those commands and ``input_delay_s``
    delays every command (:mod:`tsdesign.sim.command_path`), to fly a margin."""
    from .sim.command_path import DelayedInputs, GainedLaw

    if input_delay_s is not None:
        if not (isinstance(input_delay_s, int | float) and math.isfinite(input_delay_s) and input_delay_s > 0):
            raise InvalidInput(f"--input-delay-s must be a positive number of seconds, got {input_delay_s!r}")
    from .lmi import Design, GainSchedule, ReferenceModel, VertexBlend
    from .sim.laws import GainScheduledLaw, PDCLaw

    check_time_scale(t_final_scale)
    folder = Path(folder)
    check_controller_folder(folder, "`tsdesign design --out`")
    recipe = load_recipe(recipe_path)
    rs = recipe.require("reference")
    cs = recipe.controller
    ss = recipe.require("simulation")
    check_flight_cost(recipe, recipe.plant.build(), t_final_scale)
    saved = None if law is None else saved_law(folder, law)
    design = saved if isinstance(saved, Design) else Design.load(folder / "controller")
    ts = TSModel.load(folder / "ts_model")
    plant = recipe.plant.build()
    known = set(plant.state_names) | {u + POSITION_SUFFIX for u in plant.input_names}
    if not set(ts.state_names) <= known or tuple(ts.input_names) != tuple(plant.input_names):
        raise ModelDefinitionError(f"controller folder {folder}: its TS model (states {list(ts.state_names)}, inputs "
                                   f"{list(ts.input_names)}) is not a model of the recipe's plant "
                                   f"{recipe.plant.aircraft!r} (states {list(plant.state_names)}, inputs "
                                   f"{list(plant.input_names)}); fly it with the recipe it was designed from")
    n_a = ts.n_states + len(rs.A_m) + len(rs.outputs)
    if design.K and np.shape(design.K[0]) != (ts.n_inputs, n_a):
        raise ModelDefinitionError(f"controller folder {folder}: controller gains are {np.shape(design.K[0])}, the "
                                   f"recipe's augmented system needs {(ts.n_inputs, n_a)} (another reference model?)")
    fam = None
    if cs.offsets == "reference-trim":
        fam = trim_family_of(plant, recipe.polytope, f"{recipe.path.name}: polytope")
    step = PolytopeStep(ts, plant, trim_family=fam)
    trim = initial_trim(plant, ss)
    offset = law_offsets(cs.offsets, step, plant, trim)
    name = law if law is not None else f"PDC {design.condition}"
    if isinstance(saved, GainSchedule):
        flown = GainScheduledLaw.from_schedule(saved, offset=plant_offsets(cs.offsets, offset, trim), name=name)
    else:
        flown = PDCLaw(saved if isinstance(saved, VertexBlend) else design, ts, offset=offset, name=name)
    if input_gains:
        flown = GainedLaw(flown, tuple(plant.input_names), input_gains)
        name += " with " + ", ".join(f"{k} x{v:g}" for k, v in input_gains.items())
        flown.name = name
    if input_delay_s is not None:
        delayed = DelayedInputs(plant, input_delay_s)
        trim = Trim(np.concatenate([trim.x, delayed.rest(trim.u)]), trim.u, trim.residual, delayed.state_names,
                    trim.input_names, dict(trim.info))
        step = PolytopeStep(ts, delayed, trim_family=fam)
        name += f", commands delayed {input_delay_s * 1000:g} ms"
        flown.name = name
    t0 = time.perf_counter()
    runs = fly_recipe(recipe, step, ReferenceModel(rs.A_m, rs.B_m, rs.C_m), {name: flown}, trim=trim,
                      progress=progress, t_final_scale=t_final_scale, estimator=recipe_estimator(recipe, ts, plant))
    certified = saved if isinstance(saved, Design) else (design if saved is None else None)
    return SavedFlight(runs, name, certified, ts, recipe, trim, {"closed_loop": time.perf_counter() - t0})


@dataclass
class Analysis:
    """What :func:`analyze_saved` found: results.json's ``engineering`` and ``noise_to_command``, and
    the design and models it was computed on."""

    recipe: Recipe
    law: str
    engineering: dict[str, Any]
    noise: list[dict[str, Any]]
    design: Any
    augmented: Any
    wall_time_s: float = 0.0


def analyze_saved(recipe_path: str | Path, folder: str | Path, *, law: str | None = None) -> Analysis:
    """``tsdesign analyze RECIPE CONTROLLER``: the margins of a saved PDC law at its frozen points
    (:func:`~tsdesign.lmi.engineering.analyze_design`, the actuators' lags of the recipe's plant
    added unless the design model has them) and its noise-to-command table."""
    from .lmi import Design, ReferenceModel, model_reference
    from .stages import engineering_verdict

    t0 = time.perf_counter()
    folder = Path(folder)
    check_controller_folder(folder, "`tsdesign design --out` or `tsdesign landing --out`")
    recipe = load_recipe(recipe_path)
    rs, ls = recipe.require("reference"), recipe.require("lmi")
    design = saved_law(folder, law) if law is not None else Design.load(folder / "controller")
    if not isinstance(design, Design):
        raise InvalidInput(f"--law {law!r} is a {type(design).__name__}: tsdesign analyze takes a PDC law "
                           "(a Design: gains K_i per vertex)")
    ts = TSModel.load(folder / "ts_model")
    plant = recipe.plant.build()
    aug = model_reference(ts, ReferenceModel(rs.A_m, rs.B_m, rs.C_m), outputs=list(rs.outputs),
                          effort_weight=ls.effort_weight)
    if design.K and np.shape(design.K[0]) != (ts.n_inputs, aug.n_a):
        raise ModelDefinitionError(f"controller folder {folder}: controller gains are {np.shape(design.K[0])}, the "
                                   f"recipe's augmented system needs {(ts.n_inputs, aug.n_a)} (another recipe?)")
    glide = recipe.landing.glide_reference if recipe.landing is not None else "path"
    eng, noise = engineering_verdict(design, aug, ts, plant, recipe, recipe_estimator(recipe, ts, plant),
                                     glide_reference=glide)
    return Analysis(recipe, law or f"PDC {design.condition}", eng, noise, design, aug, time.perf_counter() - t0)
