"""The stages of a recipe's design: plant → polytope → LMI → the laws compared → the flights.

Each stage is a function of the recipe (:class:`~tsdesign.recipe.Recipe`, its
sections parsed into typed specs) and of the previous stages' typed results
(:class:`PolytopeStep`, ...), so that scripts can stop after any of them
(``tsdesign polytope`` stops after the polytope) and a stage never re-reads the
recipe's text.  :mod:`tsdesign.design_outputs` writes what they produce;
:func:`tsdesign.design.run_design` runs them in order.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .aircraft.base import NonlinearModel
from .aircraft.trim import TrimFamily, TrimmablePlant
from .errors import InfeasibleDesign, ModelDefinitionError, TsdesignError
from .polytope import (
    JacobianSampler,
    TPResult,
    TSModel,
    check_grid_memory,
    difference_quotient_qlpv,
    nearest_trim,
    sector_nonlinearity,
    tp_transform,
    with_actuator_lags,
)
from .polytope.actuators import POSITION_SUFFIX
from .recipe import Recipe, load_recipe

__all__ = ["ComparisonStep", "CoveredCorner", "PolytopeStep", "SynthesisStep", "actuator_lags", "augmented_model",
           "build_polytope", "check_before_work", "check_flight_cost", "check_time_scale", "compare_laws",
           "constraint_costs", "design_polytope",
           "design_one", "fly_one", "fly_recipe", "initial_trim", "input_bounds_for", "law_file_stem", "law_files",
           "law_offsets", "ordered_weights", "plant_offsets", "recipe_weights", "synthesis_step", "synthesize_recipe",
           "trim_family_of", "trimmable", "command_weights_of", "coverage_corners", "coverage_models",
           "frozen_points", "actuator_lags_to_add", "engineering_verdict",
           "unit_lookup"]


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
    covered: list = field(default_factory=list)  # the [lmi.coverage] corners (CoveredCorner), set by the LMI stage

    def summary(self) -> str:
        if self.tp is not None:
            return self.tp.summary()
        info = self.ts_model.info
        return (f"sector-nonlinearity model: {info['premises']} premises, {info['vertices']} vertices; "
                f"exactness max |A_TS - A(z)| = {info['exactness_max_abs']:.3g} "
                f"(relative {info['exactness_max_rel']:.3g}) at {info['exactness_points']} random points")


def trimmable(plant: NonlinearModel, where: str) -> TrimmablePlant:
    if not isinstance(plant, TrimmablePlant):
        raise ModelDefinitionError(f"{where}: this step needs a plant with level trims and trim families "
                                   "(the F-16, the A310 longitudinal channel), got "
                                   f"{type(plant).__name__}")
    return plant


def trim_family_of(plant: NonlinearModel, spec, where: str) -> TrimFamily:
    """The trim family over the TP domain's (speed, altitude) ranges, ``spec.trim_family`` points, at the
    recipe's flight-path angle (level by default)."""
    tp = trimmable(plant, f"{where}: method 'tp'")
    dom = dict(zip(spec.params, spec.domain, strict=True))
    sp, al = tp.speed_state, tp.altitude_state
    for need in (sp, al):
        if need not in dom:
            raise ModelDefinitionError(f"{where}.domain must include {need} (the trim family is over {sp}, {al})")
    nv, nh = spec.trim_family
    return tp.trim_family(np.linspace(*dom[sp], nv), np.linspace(*dom[al], nh),
                          flight_path_angle_rad=spec.trim_flight_path_rad)


def build_polytope(recipe: Recipe, plant: NonlinearModel | None = None, *, progress: bool | None = None
                   ) -> PolytopeStep:
    """The TS polytope the recipe asks for."""
    t0 = time.perf_counter()
    spec = recipe.require("polytope")
    plant = plant if plant is not None else recipe.plant.build()
    where = f"{recipe.path.name}: polytope"
    if spec.method == "tp":
        missing = [p for p in spec.params if p not in plant.state_names]
        if missing:
            raise ModelDefinitionError(f"{where}.domain: {missing} are not states of the plant {plant.state_names}")
        dom = dict(zip(spec.params, spec.domain, strict=True))
        counts = list(spec.grid)
        check_grid_memory(f"{where}: field 'polytope.grid'", counts[0] if len(set(counts)) == 1 else counts, counts,
                          len(plant.state_names), len(plant.input_names))  # before the trims and the samples
        fam = trim_family_of(plant, spec, where)
        tp_plant = trimmable(plant, where)
        sampler = JacobianSampler(plant, spec.params,
                                  nearest_trim(fam, airspeed=tp_plant.speed_state, altitude=tp_plant.altitude_state),
                                  side=spec.jacobian_side)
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


def load_and_build_polytope(path: str | Path, *, progress: bool | None = None) -> PolytopeStep:
    return build_polytope(load_recipe(path), progress=progress)


def synthesize_recipe(recipe: Recipe, step: PolytopeStep, *, progress: bool | None = None,
                      covered: list | None = None, estimator=None):
    """(ReferenceModel, AugmentedTS, Design) of the recipe's [reference] and [lmi]; ``covered`` (a
    list) receives the [lmi.coverage] corners (:class:`CoveredCorner`) the design covers;
    ``estimator`` (:func:`recipe_estimator`): checked to serve the law on every corner
    (:func:`tsdesign.lmi.observer.observer_covers`) before the LMIs."""
    from .lmi import ReferenceModel, synthesize

    rs = recipe.require("reference")
    ls = recipe.require("lmi")
    ref = ReferenceModel(rs.A_m, rs.B_m, rs.C_m)
    missing = [o for o in rs.outputs if o not in step.ts_model.state_names]
    if missing:
        raise ModelDefinitionError(f"{recipe.path.name}: reference.outputs {missing} are not states of the TS "
                                   f"model {step.ts_model.state_names}")
    aug = augmented_model(recipe, step, ref)
    bounds = input_bounds_for(ls.input_bounds, step.ts_model, ref.n_states, rs.outputs, step.plant, recipe.path.name)
    covers = coverage_models(recipe, step, progress=progress) if ls.coverage else []
    for c in covers:
        c.augmented = augmented_model(recipe, step, ref, ts_model=c.ts_model)
    if covers and estimator is not None:
        from .lmi.observer import observer_covers

        why = observer_covers(estimator.observer, step.ts_model, [(c.label, c.ts_model) for c in covers])
        if why:
            raise ModelDefinitionError(f"{recipe.path.name}: field 'controller.observer' with 'lmi.coverage': "
                                       f"{why[0]}")
    design = synthesize(aug, condition=ls.condition, mu=ls.mu, phi=ls.phi, solver=ls.solver, margin=ls.margin,
                        relaxation=ls.relaxation, progress=progress, pole_region=ls.pole_region,
                        input_bounds=bounds, gain_bound=ls.gain_bound, h2_bound=ls.h2_bound,
                        sample_time_s=ls.sample_time_s,
                        coverage=[c.augmented for c in covers] or None,
                        coverage_labels=[c.label for c in covers] or None,
                        command_weights=command_weights_of(ls.command_weights, step.ts_model, recipe.path.name))
    if covers and design.constraints.get("coverage") is not None:
        design.constraints["coverage"]["corners"] = [c.as_dict() for c in covers]
    if covered is not None:
        covered.extend(covers)
    step.covered = covers
    return ref, aug, design


def command_weights_of(spec: dict[str, tuple[float, float]] | None, ts: TSModel, source: str):
    """The recipe's ``[lmi] command_weights`` as :class:`tsdesign.lmi.frequency_weights.CommandWeight`
    (None without them); an input the TS model does not have is one line naming the field."""
    from .lmi.frequency_weights import CommandWeight

    if not spec:
        return None
    bad = [k for k in spec if k not in ts.input_names]
    if bad:
        raise ModelDefinitionError(f"{source}: field 'lmi.command_weights': {bad} are not inputs of the TS model "
                                   f"{list(ts.input_names)}")
    return [CommandWeight(k, gain=g, corner_rad_s=w) for k, (g, w) in spec.items()]


@dataclass
class CoveredCorner:
    """The aircraft at one corner of ``[lmi.coverage]``: its overrides, its TS model on the nominal
    weighting functions (:func:`tsdesign.polytope.tp.tp_project`), the projection's residual and the
    augmented model the LMIs, the frozen check and the verdict read."""

    label: str
    overrides: dict[str, float]
    ts_model: TSModel
    projection_residual: dict[str, float]
    sampling_s: float
    augmented: Any = None  # its augmented model (the recipe's reference and weights), set by synthesize_recipe

    def as_dict(self) -> dict[str, Any]:
        return {"label": self.label, "overrides": dict(self.overrides),
                "projection_residual": dict(self.projection_residual), "sampling_s": round(self.sampling_s, 3)}


def coverage_corners(recipe: Recipe) -> list[tuple[str, dict[str, float]]]:
    """(label, aircraft overrides) of every corner of ``[lmi.coverage]`` (none without it); each
    corner's aircraft is loaded here (unknown keys and non-physical values refused before any work)."""
    import itertools

    from .aircraft import load_aircraft

    ls = recipe.lmi
    if ls is None or not ls.coverage:
        return []
    where = f"{recipe.path.name}: table 'lmi.coverage'"
    poly = recipe.polytope
    if poly is None or poly.method != "tp":
        raise ModelDefinitionError(f"{where} covers the aircraft's dispersions on a TP model's weighting functions "
                                   "(polytope.method = 'tp'); a sector model's weights depend on the parameters")
    keys = list(ls.coverage)
    out = []
    for corner in itertools.product(*(ls.coverage[k] for k in keys)):
        over = {**(recipe.plant.overrides or {}), **dict(zip(keys, corner, strict=True))}
        try:
            load_aircraft(recipe.plant.aircraft, overrides=over)
        except TsdesignError as exc:
            raise ModelDefinitionError(f"{where}: the corner {dict(zip(keys, corner, strict=True))}: {exc}") from None
        out.append((" ".join(f"{k.rsplit('.', 1)[-1]}={v:g}" for k, v in zip(keys, corner, strict=True)),
                    dict(zip(keys, corner, strict=True))))
    return out


def coverage_models(recipe: Recipe, step: PolytopeStep, *, progress: bool | None = None) -> list[CoveredCorner]:
    """The TS model of the aircraft at every corner of ``[lmi.coverage]``: the corner's plant, its
    own trim family and Jacobians on the nominal grid (each costs the nominal polytope's sampling),
    written on the nominal weighting functions (:func:`tsdesign.polytope.tp.tp_project`), with the
    actuators' lags when the design model has them."""
    import dataclasses

    from .polytope import with_actuator_lags
    from .polytope.tp import tp_project

    ls, spec = recipe.require("lmi"), recipe.require("polytope")
    if step.tp is None:
        raise ModelDefinitionError(f"{recipe.path.name}: table 'lmi.coverage' needs the TP model's weighting "
                                   "functions (polytope.method = 'tp')")
    where = f"{recipe.path.name}: lmi.coverage"
    out = []
    for label, corner in coverage_corners(recipe):
        t0 = time.perf_counter()
        plant_spec = dataclasses.replace(recipe.plant, overrides={**(recipe.plant.overrides or {}), **corner})
        try:
            plant = plant_spec.build()
            fam = trim_family_of(plant, spec, where)
            tp_plant = trimmable(plant, where)
            sampler = JacobianSampler(plant, spec.params, nearest_trim(fam, airspeed=tp_plant.speed_state,
                                                                       altitude=tp_plant.altitude_state),
                                      side=spec.jacobian_side)
            ts, residual = tp_project(step.tp, sampler, progress=progress)
        except TsdesignError as exc:
            raise ModelDefinitionError(f"{recipe.path.name}: table 'lmi.coverage': the aircraft at the corner "
                                       f"{corner} cannot be sampled over the polytope's domain ({exc}); narrow the "
                                       "range, or the domain") from None
        if ls.actuator_lags:
            ts = with_actuator_lags(ts, actuator_lags(plant))
        out.append(CoveredCorner(label, corner, ts, residual, time.perf_counter() - t0))
    return out


def augmented_model(recipe: Recipe, step: PolytopeStep, ref, output_weights: list[float] | None = None,
                    input_weights: list[float] | None = None, ts_model: TSModel | None = None):
    """The recipe's augmented TS model (its [lmi] effort, output and input weights);
    ``output_weights`` (in the order of the tracked outputs) and ``input_weights``
    (in the order of the inputs) replace the recipe's, as a ``[[baselines.variants]]``
    entry does; what is not given stays the recipe's.  ``ts_model``: another TS model with the
    step's states (a covered corner's, :func:`coverage_models`) in place of the step's."""
    from .lmi import model_reference

    rs, ls = recipe.require("reference"), recipe.require("lmi")
    own = recipe_weights(recipe, step)
    ts = step.ts_model if ts_model is None else ts_model
    Bd, names = disturbance_input(ls.disturbance, ts, recipe.path.name)
    return model_reference(ts, ref, outputs=list(rs.outputs), effort_weight=ls.effort_weight,
                           output_weights=own["output_weights"] if output_weights is None else output_weights,
                           input_weights=own["input_weights"] if input_weights is None else input_weights,
                           disturbance_input=Bd, disturbance_names=names, rate_weights=ls.rate_weights)


def disturbance_input(spec: dict[str, dict[str, float]] | None, ts_model,
                      source: str) -> tuple[np.ndarray | None, list[str] | None]:
    """B_w (n, n_w) and the names of w from a recipe's ``[lmi.disturbance]`` (None, None without one);
    a state the TS model does not have is refused, naming it."""
    if not spec:
        return None, None
    states = list(ts_model.state_names)
    Bd = np.zeros((len(states), len(spec)))
    for k, (name, column) in enumerate(spec.items()):
        bad = [s for s in column if s not in states]
        if bad:
            raise ModelDefinitionError(f"{source}: [lmi.disturbance] {name}: {bad} are not states of the TS model "
                                       f"{states}")
        for s, v in column.items():
            Bd[states.index(s), k] = v
    return Bd, list(spec)


def recipe_weights(recipe: Recipe, step: PolytopeStep, spec: Any = None,
                   where: str = "lmi") -> dict[str, list[float] | None]:
    """The output and input weights of ``spec`` (the recipe's [lmi] when None, or a
    ``[[baselines.variants]]`` entry, named ``where`` in errors), in the order of the
    tracked outputs and of the design model's inputs (None where not given)."""

    rs = recipe.require("reference")
    spec = recipe.require("lmi") if spec is None else spec
    return {"output_weights": ordered_weights(spec.output_weights, rs.outputs, recipe.path.name, where),
            "input_weights": ordered_weights(spec.input_weights, step.ts_model.input_names, recipe.path.name, where,
                                             "input_weights", "inputs")}


def ordered_weights(weights: dict[str, float] | None, outputs, source: str, where: str, key: str = "output_weights",
                    what: str = "tracked outputs") -> list[float] | None:
    """The recipe's output (or input) weights in the order of ``outputs`` (missing ones weigh 1)."""
    if weights is None:
        return None
    unknown = [k for k in weights if k not in outputs]
    if unknown:
        raise ModelDefinitionError(f"{source}: field '{where}.{key}': {unknown} are not {what} {list(outputs)}")
    return [float(weights.get(o, 1.0)) for o in outputs]


def input_bounds_for(spec, ts_model, n_m: int, outputs, plant, source: str):
    """The :class:`~tsdesign.lmi.InputBounds` of a recipe's ``input_bounds`` table,
    its names and unit suffixes checked against the design model (``ts_model``
    with a reference model of ``n_m`` states tracking ``outputs``; None: no table)."""
    from .lmi.input_bounds import augmented_state_names

    if spec is None:
        return None
    units = {n: plant.state_layout.unit(n) for n in plant.state_names}
    units.update({n: plant.input_layout.unit(n) for n in plant.input_names})
    units.update({n + POSITION_SUFFIX: plant.input_layout.unit(n) for n in plant.input_names})
    inputs = tuple(ts_model.input_names)
    states = augmented_state_names(states=ts_model.state_names, n_m=n_m, outputs=outputs)
    for label, field_ in spec.fields.items():
        rate = label.startswith("rate of ")
        name = label[len("rate of "):] if rate else label
        allowed = inputs if (name in spec.bounds.limits or rate) else states
        if name not in allowed:
            what = "an input of the design model" if allowed is inputs else "an augmented state"
            raise ModelDefinitionError(f"{source}: field {field_!r}: {name!r} is not {what}; allowed: "
                                       f"{list(allowed)} (with a unit suffix)")
        si = units.get(name)
        if rate:
            si = None if not si else ("rad/s" if si == "rad" else "m/s" if si == "m" else None)
        name = label
        if si and si != spec.units[name] and not (si == "-" and spec.units[name] == "%"):
            raise ModelDefinitionError(f"{source}: field {field_!r}: {name!r} is in {si}, the suffix says "
                                       f"{spec.units[name]}")
    return spec.bounds


def actuator_lags(plant: NonlinearModel) -> dict[str, float]:
    """The time constants of the plant's actuators (s; 0 for lag-free channels)."""
    if plant.actuators is None:
        raise ModelDefinitionError("lmi.actuator_lags needs a plant with actuator models")
    return {spec.name: spec.time_constant_s for spec in plant.actuators.specs}


def design_polytope(recipe: Recipe, *, progress: bool | None = None) -> PolytopeStep:
    """The recipe's design model: :func:`build_polytope`, with the actuators' first-order lags
    as states where ``[lmi] actuator_lags`` asks for them (polytope/actuators.py)."""
    lags = recipe.require("lmi").actuator_lags
    step = build_polytope(recipe, progress=progress)
    if lags:
        step.ts_model = with_actuator_lags(step.ts_model, actuator_lags(step.plant))
    return step


def law_offsets(mode: str, step: PolytopeStep, plant, trim):
    from .sim.laws import TrimOffsets

    ts = step.ts_model
    if mode == "fixed":  # the initial trim, in the TS model's state order (actuators rest at their trim input)
        values = dict(zip(plant.state_names, trim.x, strict=True))
        values.update({u + POSITION_SUFFIX: v for u, v in zip(plant.input_names, trim.u, strict=True)})
        return (np.array([values[s] for s in ts.state_names]), trim.u)
    if mode == "model":
        return None
    if ts.n_states != len(plant.state_names):
        raise ModelDefinitionError("controller.offsets = 'reference-trim' is not available with lmi.actuator_lags "
                                   "(the trim family has no actuator states); use 'fixed'")
    fam = step.trim_family
    if fam is None:
        raise ModelDefinitionError("controller.offsets = 'reference-trim' needs a trim family (a TP polytope)")
    tp = trimmable(plant, "controller.offsets = 'reference-trim'")
    return TrimOffsets(fam, plant.state_names, speed=tp.speed_state, altitude=tp.altitude_state)


def plant_offsets(mode: str, offset, trim):
    """The offsets of a law on the plant's own states (gain scheduling): for "fixed" the initial
    trim itself, whatever extra (actuator) states the TS model's offsets carry."""
    return (trim.x, trim.u) if mode == "fixed" else offset


def check_time_scale(scale: float) -> None:
    """``--time-scale`` (``t_final_scale``): a positive finite number."""
    import math

    if not (isinstance(scale, int | float) and math.isfinite(scale) and scale > 0):
        raise ModelDefinitionError(f"--time-scale (t_final_scale) must be a positive number that scales the "
                                   f"manoeuvre durations, got {scale!r}")


def check_before_work(recipe: Recipe, rs):
    """What can be checked before the polytope and the LMIs, in the order a
    reader fixes it: the plant builds, the tracked outputs are its states,
    the manoeuvres, the initial state trims and lies in the polytope's box.
    Returns (plant, SimulationSpec, initial trim)."""

    plant = recipe.plant.build()
    missing = [o for o in rs.outputs if o not in plant.state_names]
    if missing:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'reference.outputs': {missing} are not states of the "
                                   f"plant; its states are {list(plant.state_names)}")
    ss = recipe.require("simulation")
    try:
        trim = initial_trim(plant, ss)
    except TsdesignError as exc:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'simulation.initial' "
                                   f"(V {ss.initial_airspeed_m_s} m/s, h {ss.initial_altitude_m} m) does not trim: "
                                   f"{exc}") from None
    poly = recipe.polytope
    if poly is not None and poly.method == "tp":
        for name, (lo, hi) in zip(poly.params, poly.domain, strict=False):
            if name in plant.state_names:
                v = float(trim.x[plant.state_names.index(name)])
                if not lo <= v <= hi:
                    raise ModelDefinitionError(
                        f"{recipe.path.name}: field 'simulation.initial': the initial trim has {name} = {v:.6g} "
                        f"(SI), outside the polytope domain [{lo:.6g}, {hi:.6g}] of 'polytope.domain'")
    coverage_corners(recipe)  # [lmi.coverage]: every corner's aircraft loads (keys, ranges) before any sampling
    return plant, ss, trim


FLIGHT_MEMORY_FACTOR = 4  # a flight's recorded grids held at once: the passes of its check and its result
FLIGHT_EXTRA_COLUMNS = 64  # per output sample besides the loop state: commands, inputs, references, weights...


def check_flight_cost(recipe: Recipe, plant: NonlinearModel, t_final_scale: float = 1.0) -> None:
    """Refuse, before any work, a manoeuvre whose recorded time grid cannot fit in memory
    (``t_final_s`` or ``--time-scale`` too large for the output interval ``dt_s``)."""
    from .budget import check_fits

    rs, ss = recipe.require("reference"), recipe.require("simulation")
    width = (len(plant.state_names) + 2 * len(plant.input_names) + len(rs.A_m) + 2 * len(rs.outputs)
             + FLIGHT_EXTRA_COLUMNS)
    for k, man in enumerate(ss.manoeuvres):
        samples = man.t_final_s * t_final_scale / ss.dt_s + 1.0
        field, value = ((f"{recipe.path.name}: field 'manoeuvres[{k}].t_final_s'", man.t_final_s)
                        if t_final_scale == 1.0 else ("--time-scale", t_final_scale))
        check_fits(field, value, samples * width * 8.0 * FLIGHT_MEMORY_FACTOR,
                   f"manoeuvre {man.name!r}: {samples:.3g} output samples of {ss.dt_s} s "
                   f"({man.t_final_s * t_final_scale:.3g} s of flight)",
                   allowed="shorten the manoeuvre or lengthen [simulation] dt_s")


def initial_trim(plant: NonlinearModel, ss):
    return trimmable(plant, "simulation.initial").trim(airspeed_m_s=ss.initial_airspeed_m_s,
                                                         altitude_m=ss.initial_altitude_m)


def fly_recipe(recipe: Recipe, step: PolytopeStep, ref, laws: dict[str, Any], *, trim=None,
               progress: bool | None = None, t_final_scale: float = 1.0,
               workers: int = 1, estimator=None) -> dict[str, dict[str, Any]]:
    """Every manoeuvre of the recipe with every law, on the nonlinear plant,
    from ``trim`` (default: the recipe's [simulation] initial trim); the
    flights are independent and run on ``workers`` processes
    (:mod:`tsdesign.parallel`).  ``estimator`` (:func:`recipe_estimator`): the PDC laws fly
    on its estimate."""
    from .parallel import map_tasks
    from .sim.feasibility import reference_feasibility
    from .sim.references import RampSequence

    rs = recipe.require("reference")
    cs = recipe.controller
    ss = recipe.require("simulation")
    plant = step.plant
    if trim is None:
        trim = initial_trim(plant, ss)
    y0 = [trim.x[plant.state_names.index(o)] for o in rs.outputs]
    limits = plant.actuators.limits(trim.u)
    tp = trimmable(plant, "the reference-feasibility check")
    tasks, keys, names, warned = [], [], [], {}
    for man in ss.manoeuvres:
        r = RampSequence(y0, [(t, rs.outputs.index(o), tgt, rate) for t, o, tgt, rate in man.commands],
                         channel_names=rs.outputs)
        warned[man.name] = []
        if {tp.speed_state, tp.altitude_state} == set(rs.outputs):
            warned[man.name] = reference_feasibility(tp, r, man.t_final_s * t_final_scale, limits,
                                                     speed_index=rs.outputs.index(tp.speed_state),
                                                     altitude_index=rs.outputs.index(tp.altitude_state))
        for name, law in laws.items():
            one_bar = progress if workers == 1 and len(laws) * len(ss.manoeuvres) == 1 else False
            est = estimator if estimator is not None and reads_estimate(law) else None
            tasks.append((plant, law, ref, tuple(rs.outputs), trim, r, man.t_final_s * t_final_scale, ss.dt_s,
                          cs.sample_time_s, cs.anti_windup, cs.tracking_time_s, one_bar, est))
            keys.append((man.name, name))
            names.append(f"{name} / {man.name}")
    flown = map_tasks(fly_one, tasks, workers=workers, progress=progress if len(tasks) > 1 else False,
                      desc="flying", names=names)
    runs: dict[str, dict[str, Any]] = {man.name: {} for man in ss.manoeuvres}
    for (man_name, name), res in zip(keys, flown, strict=True):
        res.info["reference_feasibility"] = warned[man_name]
        runs[man_name][name] = res
    return runs


def fly_one(plant, law, ref, outputs, trim, reference, t_final, dt, sample_time, anti_windup, tracking_time_s,
            progress=False, estimator=None):
    """One closed-loop flight (a module-level function: it runs on worker processes)."""
    from .sim.closed_loop import closed_loop

    return closed_loop(plant, law, ref, outputs=list(outputs), trim=trim, reference=reference, t_final=t_final,
                       dt=dt, sample_time=sample_time, anti_windup=anti_windup, tracking_time_s=tracking_time_s,
                       progress=progress, estimator=estimator)


def reads_estimate(law) -> bool:
    """Whether a law flies with the recipe's observer: a PDC blend (its weights schedule the
    observer); a classical gain schedule reads its states true."""
    from .sim.laws import PDCLaw

    return isinstance(law, PDCLaw)


def recipe_estimator(recipe: Recipe, ts_model: TSModel, plant):
    """The :class:`~tsdesign.sim.estimator.Estimator` of ``[controller] observer`` (None without
    one): the observer designed on the TS model (tsdesign.lmi.observer), its measured states checked
    against the plant model's ``[sensors]``.  Designed once per run and handed to the flights and
    the verdict."""
    spec = recipe.controller.observer
    if spec is None:
        return None
    from .lmi.observer import design_observer
    from .sim.estimator import Estimator

    declared = plant.sensor_errors
    if declared is not None and any(s not in declared for s in spec.measured):
        bad = [s for s in spec.measured if s not in declared]
        raise ModelDefinitionError(f"{recipe.path.name}: field 'controller.observer.measured': {bad} have no sensor "
                                   f"in the aircraft model's [sensors] ({list(declared)})")
    try:
        obs = design_observer(ts_model, spec.measured, decay_rad_s=spec.decay_rad_s, model_only=spec.model_only)
    except (ValueError, InfeasibleDesign) as exc:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'controller.observer': {exc}") from None
    obs.law_reads = spec.law_reads
    return Estimator(ts_model, obs)


def design_one(aug, condition: str, kwargs: dict[str, Any]):
    """One extra LMI design of a comparison (module-level: it runs on worker processes)."""
    from .lmi import synthesize

    return synthesize(aug, condition=condition, throw=False, progress=False, **kwargs)


def constraint_costs(extra, done, reweighted: set[str], design, ls, comparison, baselines) -> None:
    """What each constrained variant of a comparison costs in γ: its γ against the
    design of the same condition and weights without constraints, when the
    comparison has one (the main design, or an extra condition); recorded as
    ``baselines[name]["constraint_cost"]`` and in the comparison's text; ``reweighted``:
    the variants with weights of their own."""
    plain: dict[str, tuple[str, Any]] = {}
    if ls.pole_region is None and ls.input_bounds is None and design.ok:
        plain[design.condition] = (f"PDC {design.condition}", design)
    for (name, cond, region, bounds), d2 in zip(extra, done, strict=True):
        if region is None and bounds is None and name not in reweighted and d2.ok:
            plain.setdefault(cond, (name, d2))
    for (name, cond, region, bounds), d2 in zip(extra, done, strict=True):
        if region is None and bounds is None:
            continue
        against = None if name in reweighted else plain.get(cond)
        if against is None or not d2.ok:
            baselines[name]["constraint_cost"] = {
                "against": None, "note": "no verified design of the same condition and weights without the "
                                         "constraints in this comparison"}
            continue
        g0, g = against[1].gamma, d2.gamma
        baselines[name]["constraint_cost"] = {"against": against[0], "gamma_without": g0, "gamma": g,
                                              "ratio": g / g0}
        comparison[name]["what"] += f"; the constraints cost gamma {g0:.4g} -> {g:.4g} (x{g / g0:.3g}, against " \
                                    f"'{against[0]}')"


def law_file_stem(name: str) -> str:
    """A file name for a law name ("T1-Q, V 1.2" -> "T1-Q_V_1.2"; dots are kept: the saved files
    append their extension, :func:`tsdesign._files.saved_file`)."""
    import re

    return re.sub(r"[^A-Za-z0-9.-]+", "_", name).strip("_.") or "law"


def law_files(names) -> dict[str, str]:
    """Each law's file stem, one per name: :func:`law_file_stem`, with ``~2``, ``~3``, ... where
    two names would share one ("a b" and "a_b"); compared without case, for file systems that
    ignore it.  ``controllers/index.json`` records the map (:func:`tsdesign.design.saved_law`)."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for name in names:
        stem = base = law_file_stem(name)
        k = 1
        while stem.lower() in used:
            k += 1
            stem = f"{base}~{k}"
        used.add(stem.lower())
        out[name] = stem
    return out


@dataclass
class SynthesisStep:
    """The LMI stage: the reference model, the augmented TS model, the Design and its frozen H∞ norms."""

    reference_model: Any
    augmented: Any
    design: Any
    frozen: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)  # "lmi", "frozen_hinf" (s)
    frozen_poles: Any = None  # (points, n_a) complex: the frozen loops' poles (the first r at the vertices)


@dataclass
class ComparisonStep:
    """The laws a recipe flies: its own design's, and with ``compare`` the [baselines] (gain
    scheduling, vertex blend, other conditions and variants); their designs by name (saved as
    controllers/), their records (results.json "baselines") and the comparison table's rows."""

    laws: dict[str, Any]
    designs: dict[str, Any] = field(default_factory=dict)
    baselines: dict[str, Any] = field(default_factory=dict)
    comparison: dict[str, Any] = field(default_factory=dict)
    wall_time_s: float = 0.0

    @property
    def own_law(self) -> str:
        """The name of the recipe's own law (the first; the rest are its baselines)."""
        return next(iter(self.laws))


def synthesis_step(recipe: Recipe, step: PolytopeStep, *, progress: bool | None = None,
                   estimator=None) -> SynthesisStep:
    """:func:`synthesize_recipe` (``estimator``: its check on the corners) and the frozen closed
    loops' H∞ norms at 3 points per premise."""
    from .lmi import frozen_hinf
    from .lmi.analysis import pole_summary

    t0 = time.perf_counter()
    covers: list[CoveredCorner] = []
    ref, aug, design = synthesize_recipe(recipe, step, progress=progress, covered=covers, estimator=estimator)
    t1 = time.perf_counter()
    fz = frozen_hinf(design, aug, 3)
    frozen = {"points": fz["points"], "max": fz["max"], "median": float(np.median(fz["norms"])),
              "unstable": fz["unstable"], "poles": pole_summary(fz["poles"])}
    if covers and (design.constraints or {}).get("coverage") is not None:  # the same check on every corner's loops
        frozen["coverage"] = {}
        for c in covers:
            fc = frozen_hinf(design, c.augmented, 3)
            frozen["coverage"][c.label] = {"max": fc["max"], "unstable": fc["unstable"],
                                           "median": float(np.median(fc["norms"]))}
    return SynthesisStep(ref, aug, design, frozen, {"lmi": t1 - t0, "frozen_hinf": time.perf_counter() - t1},
                         frozen_poles=fz["poles"])


def compare_laws(recipe: Recipe, step: PolytopeStep, synth: SynthesisStep, trim, *, compare: bool,
                 workers: int = 1, progress: bool | None = None) -> ComparisonStep:
    """The laws to fly (:class:`ComparisonStep`): the design's PDC law and, with ``compare``, the
    recipe's [baselines] designed beside it (on ``workers`` processes) with the same weights."""
    from .sim.laws import GainScheduledLaw, PDCLaw

    t0 = time.perf_counter()
    rs, ls, cs, bs = recipe.require("reference"), recipe.require("lmi"), recipe.controller, recipe.baselines
    ref, aug, design = synth.reference_model, synth.augmented, synth.design
    plant = step.plant
    offset = law_offsets(cs.offsets, step, plant, trim)
    own = f"PDC {design.condition}"
    out = ComparisonStep({own: PDCLaw(design, step.ts_model, offset=offset, name=own)},
                         comparison={own: {"what": design.certifies,
                                           "cost": f"{design.n_lmis} LMIs, {design.solve_time_s:.1f} s solve"}})
    if not compare:
        return out
    from .lmi import REGISTRY
    from .lmi.gain_scheduling import gain_schedule, vertex_blend
    from .parallel import map_tasks

    variant_bounds = {v.name: input_bounds_for(v.input_bounds, step.ts_model, len(rs.A_m), rs.outputs, step.plant,
                                               recipe.path.name) for v in bs.variants}
    variant_weights = {v.name: recipe_weights(recipe, step, v, "baselines.variants") for v in bs.variants}
    laws, baselines, comparison, designs = out.laws, out.baselines, out.comparison, out.designs
    own_weights = recipe_weights(recipe, step)  # the baselines price errors and inputs as the design does
    if bs.gs_airspeeds_m_s is not None:
        gs = gain_schedule(plant, ref, outputs=list(rs.outputs), airspeeds_m_s=bs.gs_airspeeds_m_s,
                           altitudes_m=bs.gs_altitudes_m, effort_weight=ls.effort_weight, progress=progress,
                           **own_weights)
        laws["gain scheduling"] = GainScheduledLaw.from_schedule(gs, offset=plant_offsets(cs.offsets, offset, trim),
                                                                 name="gain scheduling")
        designs["gain scheduling"] = gs
        baselines["gain scheduling"] = gs.as_dict()
        comparison["gain scheduling"] = {
            "what": "LTI H-infinity (BRL, 5 % back-off) at level trims on a (V, h) grid, multilinear "
                    "interpolation; frozen points only",
            "cost": f"{gs.gamma.size} LTI designs, {gs.wall_time_s:.1f} s"}
    if bs.vertex_blend:
        vb = vertex_blend(step.ts_model, ref, outputs=list(rs.outputs), effort_weight=ls.effort_weight,
                          **own_weights)
        laws["vertex blend"] = PDCLaw(vb, step.ts_model, offset=offset, name="vertex blend")
        designs["vertex blend"] = vb
        baselines["vertex blend"] = {"gamma": vb.gamma, "wall_time_s": vb.wall_time_s}
        comparison["vertex blend"] = {"what": "independent LTI designs on the TS vertices, same weights",
                                      "cost": f"{len(vb.gamma)} LTI designs, {vb.wall_time_s:.1f} s"}
    extra = [(c, c, None, None) for c in bs.conditions] + [
        (v.name, v.condition, v.pole_region, variant_bounds[v.name]) for v in bs.variants]
    reweighted = {name for name, w in variant_weights.items() if any(v is not None for v in w.values())}
    augs = [augmented_model(recipe, step, ref, **variant_weights[name]) if name in reweighted else aug
            for name, *_ in extra]
    jobs = [(a, cond, dict(mu=design.mu if REGISTRY[cond].uses_mu else None, phi=ls.phi, solver=ls.solver,
                           relaxation=ls.relaxation, pole_region=region, input_bounds=bounds))
            for a, (_, cond, region, bounds) in zip(augs, extra, strict=True)]
    extra_done = map_tasks(design_one, jobs, workers=workers, progress=progress, desc="designing",
                           names=[e[0] for e in extra])
    for (name, _, region, bounds), d2 in zip(extra, extra_done, strict=True):
        baselines[name] = d2.as_dict()
        what = d2.certifies + (f"; poles of every frozen loop in {region!r}" if region is not None else "")
        w_out, w_in = variant_weights.get(name, {"output_weights": None, "input_weights": None}).values()
        if w_out is not None:
            what += f"; output weights {dict(zip(rs.outputs, w_out, strict=True))}"
        if w_in is not None:
            what += f"; input weights {dict(zip(step.ts_model.input_names, w_in, strict=True))}"
        if bounds is not None:
            what += (f"; |u - u_trim| within {dict(bounds.limits)} (SI) from the initial box "
                     f"{dict(bounds.initial_box)} (SI), reference held")
        comparison[name] = {"what": what, "cost": f"{d2.status.value}, gamma {d2.gamma:.4g}, "
                                                  f"{d2.solve_time_s:.1f} s"}
        if d2.ok:
            laws[name] = PDCLaw(d2, step.ts_model, offset=offset, name=name)
            designs[name] = d2
    constraint_costs(extra, extra_done, reweighted, design, ls, comparison, baselines)
    out.wall_time_s = time.perf_counter() - t0
    return out


def frozen_points(ts: TSModel, plant, recipe: Recipe) -> dict[str, np.ndarray]:
    """The frozen points an engineering verdict is taken at: every vertex (β = e_i), the box's
    centre, and the recipe's initial trim when it has a [simulation] section."""
    points = {f"vertex {i + 1}": np.eye(ts.n_vertices)[i] for i in range(ts.n_vertices)}
    if ts.modes:
        centre = np.array([0.5 * (lo + hi) for lo, hi in ts.bounds])
        points["box centre"] = ts.weights(centre)
    if recipe.simulation is not None and ts.modes:
        try:
            trim = initial_trim(plant, recipe.require("simulation"))
            names = list(plant.state_names)
            x = np.array([trim.x[names.index(s)] if s in names else 0.0 for s in ts.state_names])
            points["initial trim"] = ts.weights(ts.premises(x[None])[0], outside="clamp")
        except (TsdesignError, ValueError):
            pass  # a trim the TS model cannot place: the vertices and the centre stand
    return points


def actuator_lags_to_add(ts: TSModel, plant) -> np.ndarray | None:
    """The plant's actuator time constants, per input of the TS model, when the TS model does not
    have its actuators as states (None when it does, or the plant has no actuator models)."""
    if any(s.endswith(POSITION_SUFFIX) for s in ts.state_names) or plant.actuators is None:
        return None
    specs = {s.name: s for s in plant.actuators.specs}
    return np.array([specs[u].time_constant_s if u in specs else 0.0 for u in ts.input_names])


def engineering_verdict(design, aug, ts: TSModel, plant, recipe: Recipe,
                        estimator=None, corners=None, glide_reference: str = "path") -> tuple[dict[str, Any], list]:
    """results.json's ``engineering`` and ``noise_to_command`` of a PDC design: its frozen loops'
    margins at :func:`frozen_points`, the plant's actuator lags added where the model lacks them
    (:func:`~tsdesign.lmi.engineering.analyze_design`); with the run's ``estimator``
    (:func:`recipe_estimator`) the observer-based law's loops (docs/observer.md, §6).  ``corners``
    ((label, augmented model) of the [lmi.coverage] corners): the all-loop margins at the same
    frozen points of every corner's model too (``coverage``).  ``glide_reference = "deviation"``
    (a landing's ``landing.glide_reference``): the glide deviation's error (the model file's h
    sensor) reaches the law through the glide reference r_h, not through its reading of h, so its
    rows are the reference path's (:func:`~tsdesign.lmi.engineering.reference_noise`)."""
    from .lmi.delay import CERTIFIED_DELAY_MAX_S, certified_delay
    from .lmi.engineering import analyze_design, frozen_loops, noise_rms, noise_to_command

    points = frozen_points(ts, plant, recipe)
    observer = None if estimator is None else estimator.observer
    lags = actuator_lags_to_add(ts, plant)
    eng = analyze_design(design, aug, points, lags, observer=observer)
    if corners:  # the covered corners' loops at the same weights (the law reads the nominal weights)
        # (with an observer: the observer-based law's loops, the estimator on the corner's model, which is the
        # nominal one on the states it estimates: observer_covers)
        eng["coverage"] = {label: {b: v for b, v in analyze_design(design, a, points, lags,
                                                                   observer=observer)["worst"].items()
                                   if b in ("all actuators", "all sensors")} for label, a in corners}
    taus = plant.sensor_noise_time_constants or {}
    if taus:  # first-order sensor noise through the closed loop: the RMS command (docs/margins.md)
        eng["noise_rms"] = noise_rms(frozen_loops(design, aug, points, lags, observer), plant.sensor_errors or {},
                                     taus)
    T = eng.get("sample_time_s") or recipe.controller.sample_time_s
    if T:  # a law flown sampled: the delay its certificate allows (lmi/delay.py)
        eng["certified_delay"] = certified_delay(design, aug, T, max_samples=max(1, int(CERTIFIED_DELAY_MAX_S / T)))
    eng["sensor_set"] = sensor_set(ts, plant)
    if estimator is not None:  # the law reads the measured states and the estimate of the others
        eng["sensor_set"] = {**eng["sensor_set"], "measured": list(estimator.measured), "read_unmeasured": [],
                             "estimated": list(estimator.estimated),
                             "note": "the frozen margins are the observer-based law's, broken at the commands and "
                                     "at the measured states"}
        from .lmi.observer import estimate_noise

        eng["estimate_noise"] = estimate_noise(estimator.observer, ts, points, plant.sensor_errors or {},
                                               plant.sensor_noise_time_constants)
    noise = noise_to_command(design, aug, points, plant.sensor_errors)
    errors = plant.sensor_errors or {}
    if glide_reference == "deviation" and "h" in errors:
        # the altimeter's own error is not in the model file: the h rows are the glide deviation's, on r_h
        from .lmi.engineering import reference_noise

        sigma, basis = errors["h"][:2]
        rms, held = reference_noise(design, aug, points, "h", sigma, float(taus.get("h", 0.5)), basis)
        if "noise_rms" in eng:
            kept = [r for r in eng["noise_rms"] if r["sensor"] != "h"]
            eng["noise_rms"] = kept + (rms if "h" in taus else [])
        noise = [r for r in noise if r["sensor"] != "h"] + held
        eng["glide_reference"] = ("deviation: the glide deviation's error (the model file's h sensor) enters through "
                                  "the glide reference r_h = H - dZ; its rows (path 'reference') replace the "
                                  "state path's; the altimeter's own error is not in them")
    return eng, noise


def sensor_set(ts: TSModel, plant) -> dict[str, Any]:
    """Which of the TS model's states (the law reads all of them) the plant's model file declares
    measured (``[sensors]``, tsdesign/aircraft/sensors.py), and which it reads that no sensor gives."""
    declared = plant.sensor_errors or {}
    states = list(ts.state_names)
    return {"measured": [s for s in states if s in declared],
            "read_unmeasured": [s for s in states if s not in declared],
            "declared_by": "the aircraft model's [sensors]" if declared else "none: the model declares no sensors"}


def unit_lookup(plant):
    """name -> SI unit ("" when unknown) of a plant's states, inputs and actuator positions."""
    units = dict(zip(plant.state_names, plant.state_layout.units or (), strict=False))
    inputs = dict(zip(plant.input_names, plant.input_layout.units or (), strict=False))
    units.update(inputs)
    units.update({k + POSITION_SUFFIX: v for k, v in inputs.items()})
    return lambda name: units.get(name, "")
