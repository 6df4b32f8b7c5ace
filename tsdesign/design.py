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

from ._json import dumps
from ._outputs import check_destination, output_folder
from .aircraft import load_aircraft
from .aircraft.a310_longitudinal import A310Longitudinal
from .aircraft.a310_runway import A310Runway
from .aircraft.base import NonlinearModel
from .aircraft.trim import TrimFamily, TrimmablePlant
from .errors import InvalidInput, ModelDefinitionError, TsdesignError
from .polytope import (
    JacobianSampler,
    TPResult,
    TSModel,
    difference_quotient_qlpv,
    nearest_trim,
    sector_nonlinearity,
    tp_transform,
    with_actuator_lags,
)
from .polytope.actuators import POSITION_SUFFIX
from .recipe import Recipe, load_recipe

__all__ = ["PolytopeStep", "build_plant", "build_polytope", "write_polytope_outputs", "DesignRun", "run_design",
           "synthesize_recipe", "fly_recipe", "simulate_saved"]


def build_plant(recipe: Recipe) -> NonlinearModel:
    """The recipe's nonlinear plant."""
    spec = recipe.plant
    aircraft = load_aircraft(spec.aircraft, overrides=spec.overrides or None)
    try:
        model = aircraft.model(**spec.options)
    except (TypeError, ModelDefinitionError) as exc:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'plant.options': {exc}") from None
    if spec.channel == "longitudinal":
        model = A310Longitudinal(model)
    elif spec.channel == "runway":
        model = A310Runway(model)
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


def _trimmable(plant: NonlinearModel, where: str) -> TrimmablePlant:
    if not isinstance(plant, TrimmablePlant):
        raise ModelDefinitionError(f"{where}: this step needs a plant with level trims and trim families "
                                   "(the F-16, the A310 longitudinal channel), got "
                                   f"{type(plant).__name__}")
    return plant


def _trim_family(plant: NonlinearModel, spec, where: str) -> TrimFamily:
    """The trim family over the TP domain's (speed, altitude) ranges, ``spec.trim_family`` points, at the
    recipe's flight-path angle (level by default)."""
    tp = _trimmable(plant, f"{where}: method 'tp'")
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
    plant = plant if plant is not None else build_plant(recipe)
    spec = recipe.polytope
    where = f"{recipe.path.name}: polytope"
    if spec.method == "tp":
        missing = [p for p in spec.params if p not in plant.state_names]
        if missing:
            raise ModelDefinitionError(f"{where}.domain: {missing} are not states of the plant {plant.state_names}")
        dom = dict(zip(spec.params, spec.domain, strict=True))
        fam = _trim_family(plant, spec, where)
        tp_plant = _trimmable(plant, where)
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


def write_polytope_outputs(step: PolytopeStep, out: str | Path) -> dict[str, Path]:
    """Weights figure, the TS model (npz + JSON) and ``polytope.json``."""

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"model": step.ts_model.save(out / "ts_model")}
    if len(step.ts_model.modes) <= 8:
        units = {n: step.plant.state_layout.unit(n) for n in step.plant.state_names}
        step.ts_model.plot_weights(out / "weights.png", units=units)
        paths["weights"] = out / "weights.png"
    (out / "polytope.json").write_text(dumps(step.report, indent=2))
    paths["report"] = out / "polytope.json"
    return paths


def load_and_build_polytope(path: str | Path, *, progress: bool | None = None) -> PolytopeStep:
    return build_polytope(load_recipe(path), progress=progress)


# -- LMI, closed loop, report -------------------------------------------------------------

@dataclass
class DesignRun:
    """Everything ``tsdesign design`` produces."""

    recipe: Recipe
    polytope: PolytopeStep
    aug: Any
    design: Any
    runs: dict[str, dict[str, Any]]
    timings: dict[str, float]
    paths: dict[str, Path] = field(default_factory=dict)
    baselines: dict[str, Any] = field(default_factory=dict)

    def results(self) -> dict[str, Any]:
        return {
            "recipe": self.recipe.name, "recipe_file": str(self.recipe.path),
            "design": self.design.as_dict(),
            "polytope": {k: v for k, v in self.polytope.report.items() if k not in ("singular_values",)},
            "manoeuvres": {man: {law: res.metrics() for law, res in laws.items()} for man, laws in self.runs.items()},
            "baselines": self.baselines, "timings_s": self.timings,
        }


def synthesize_recipe(recipe: Recipe, step: PolytopeStep, *, progress: bool | None = None):
    """(AugmentedTS, Design) of the recipe's [reference] and [lmi]."""
    from .lmi import ReferenceModel, synthesize
    from .recipe import lmi_spec, reference_spec

    rs = reference_spec(recipe)
    ls = lmi_spec(recipe)
    ref = ReferenceModel(rs.A_m, rs.B_m, rs.C_m)
    missing = [o for o in rs.outputs if o not in step.ts_model.state_names]
    if missing:
        raise ModelDefinitionError(f"{recipe.path.name}: reference.outputs {missing} are not states of the TS "
                                   f"model {step.ts_model.state_names}")
    aug = augmented_model(recipe, step, ref)
    bounds = input_bounds_for(ls.input_bounds, step.ts_model, ref.n_states, rs.outputs, step.plant, recipe.path.name)
    design = synthesize(aug, condition=ls.condition, mu=ls.mu, phi=ls.phi, solver=ls.solver, margin=ls.margin,
                        relaxation=ls.relaxation, progress=progress, pole_region=ls.pole_region,
                        input_bounds=bounds)
    return ref, aug, design


def augmented_model(recipe: Recipe, step: PolytopeStep, ref, output_weights: list[float] | None = None,
                    input_weights: list[float] | None = None):
    """The recipe's augmented TS model (its [lmi] effort, output and input weights);
    ``output_weights`` (in the order of the tracked outputs) and ``input_weights``
    (in the order of the inputs) replace the recipe's, as a ``[[baselines.variants]]``
    entry does; what is not given stays the recipe's."""
    from .lmi import model_reference
    from .recipe import lmi_spec, reference_spec

    rs, ls = reference_spec(recipe), lmi_spec(recipe)
    own = recipe_weights(recipe, step)
    return model_reference(step.ts_model, ref, outputs=list(rs.outputs), effort_weight=ls.effort_weight,
                           output_weights=own["output_weights"] if output_weights is None else output_weights,
                           input_weights=own["input_weights"] if input_weights is None else input_weights)


def recipe_weights(recipe: Recipe, step: PolytopeStep, spec: Any = None,
                   where: str = "lmi") -> dict[str, list[float] | None]:
    """The output and input weights of ``spec`` (the recipe's [lmi] when None, or a
    ``[[baselines.variants]]`` entry, named ``where`` in errors), in the order of the
    tracked outputs and of the design model's inputs (None where not given)."""
    from .recipe import lmi_spec, reference_spec

    rs = reference_spec(recipe)
    spec = lmi_spec(recipe) if spec is None else spec
    return {"output_weights": _output_weights(spec.output_weights, rs.outputs, recipe.path.name, where),
            "input_weights": _output_weights(spec.input_weights, step.ts_model.input_names, recipe.path.name, where,
                                             "input_weights", "inputs")}


def _output_weights(weights: dict[str, float] | None, outputs, source: str, where: str, key: str = "output_weights",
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
    for name, field_ in spec.fields.items():
        allowed = inputs if name in spec.bounds.limits else states
        if name not in allowed:
            what = "an input of the design model" if allowed is inputs else "an augmented state"
            raise ModelDefinitionError(f"{source}: field {field_!r}: {name!r} is not {what}; allowed: "
                                       f"{list(allowed)} (with a unit suffix)")
        si = units.get(name)
        if si and si != spec.units[name] and not (si == "-" and spec.units[name] == "%"):
            raise ModelDefinitionError(f"{source}: field {field_!r}: {name!r} is in {si}, the suffix says "
                                       f"{spec.units[name]}")
    return spec.bounds


def _offsets(mode: str, step: PolytopeStep, plant, trim):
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
    tp = _trimmable(plant, "controller.offsets = 'reference-trim'")
    return TrimOffsets(fam, plant.state_names, speed=tp.speed_state, altitude=tp.altitude_state)


def _plant_offsets(mode: str, offset, trim):
    """The offsets of a law on the plant's own states (gain scheduling): for "fixed" the initial
    trim itself, whatever extra (actuator) states the TS model's offsets carry."""
    return (trim.x, trim.u) if mode == "fixed" else offset


def fly_recipe(recipe: Recipe, step: PolytopeStep, ref, laws: dict[str, Any], *, trim=None,
               progress: bool | None = None, t_final_scale: float = 1.0,
               workers: int = 1) -> dict[str, dict[str, Any]]:
    """Every manoeuvre of the recipe with every law, on the nonlinear plant,
    from ``trim`` (default: the recipe's [simulation] initial trim); the
    flights are independent and run on ``workers`` processes
    (:mod:`tsdesign._parallel`)."""
    from ._parallel import map_tasks
    from .recipe import controller_spec, reference_spec, simulation_spec
    from .sim.feasibility import reference_feasibility
    from .sim.references import RampSequence

    rs = reference_spec(recipe)
    cs = controller_spec(recipe)
    ss = simulation_spec(recipe, rs.outputs)
    plant = step.plant
    if trim is None:
        trim = _initial_trim(plant, ss)
    y0 = [trim.x[plant.state_names.index(o)] for o in rs.outputs]
    limits = plant.actuators.limits(trim.u)
    tp = _trimmable(plant, "the reference-feasibility check")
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
            tasks.append((plant, law, ref, tuple(rs.outputs), trim, r, man.t_final_s * t_final_scale, ss.dt_s,
                          cs.sample_time_s, cs.anti_windup, cs.tracking_time_s, one_bar))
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
            progress=False):
    """One closed-loop flight (a module-level function: it runs on worker processes)."""
    from .sim.closed_loop import closed_loop

    return closed_loop(plant, law, ref, outputs=list(outputs), trim=trim, reference=reference, t_final=t_final,
                       dt=dt, sample_time=sample_time, anti_windup=anti_windup, tracking_time_s=tracking_time_s,
                       progress=progress)


def _constraint_costs(extra, done, reweighted: set[str], design, ls, comparison, baselines) -> None:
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


def design_one(aug, condition: str, kwargs: dict[str, Any]):
    """One extra LMI design of a comparison (module-level: it runs on worker processes)."""
    from .lmi import synthesize

    return synthesize(aug, condition=condition, throw=False, progress=False, **kwargs)


def _lags(plant: NonlinearModel) -> dict[str, float]:
    """The time constants of the plant's actuators (s; 0 for lag-free channels)."""
    if plant.actuators is None:
        raise ModelDefinitionError("lmi.actuator_lags needs a plant with actuator models")
    return {spec.name: spec.time_constant_s for spec in plant.actuators.specs}


def _check_time_scale(scale: float) -> None:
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
    from .recipe import simulation_spec

    plant = build_plant(recipe)
    missing = [o for o in rs.outputs if o not in plant.state_names]
    if missing:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'reference.outputs': {missing} are not states of the "
                                   f"plant; its states are {list(plant.state_names)}")
    ss = simulation_spec(recipe, rs.outputs)
    try:
        trim = _initial_trim(plant, ss)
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
    return plant, ss, trim


def _initial_trim(plant: NonlinearModel, ss):
    return _trimmable(plant, "simulation.initial").trim(airspeed_m_s=ss.initial_airspeed_m_s,
                                                         altitude_m=ss.initial_altitude_m)


def simulate_saved(recipe_path: str | Path, folder: str | Path, *, progress: bool | None = None,
                   t_final_scale: float = 1.0, law: str | None = None) -> dict[str, dict[str, Any]]:
    """Fly a saved controller (``controller.npz/.json`` and ``ts_model.npz/.json``
    in ``folder``, as :func:`run_design` writes them) on the recipe's manoeuvres;
    ``law`` names one of a comparison's other TS laws (``controllers/<law>.npz``)."""
    from .lmi import Design, GainSchedule, ReferenceModel, VertexBlend
    from .recipe import controller_spec, reference_spec, simulation_spec
    from .sim.laws import GainScheduledLaw, PDCLaw

    _check_time_scale(t_final_scale)
    folder = Path(folder)
    missing = [f for f in ("controller.npz", "controller.json", "ts_model.npz", "ts_model.json")
               if not (folder / f).is_file()]
    if missing:
        raise InvalidInput(f"controller folder {folder}: missing {missing} (written by `tsdesign design --out`)")
    recipe = load_recipe(recipe_path)
    rs = reference_spec(recipe)
    cs = controller_spec(recipe)
    ss = simulation_spec(recipe, rs.outputs)
    saved = None
    if law is not None:
        stem = folder / "controllers" / _slug(law)
        if not stem.with_suffix(".npz").is_file():
            names = sorted(p.stem for p in (folder / "controllers").glob("*.npz"))
            raise ModelDefinitionError(f"controller folder {folder}: no saved law {law!r} "
                                       f"(saved: {names or 'none'}; `tsdesign compare` writes them)")
        saved = GainSchedule.load(stem) if law == "gain scheduling" else (
            VertexBlend.load(stem) if law == "vertex blend" else Design.load(stem))
    design = saved if isinstance(saved, Design) else Design.load(folder / "controller")
    ts = TSModel.load(folder / "ts_model")
    plant = build_plant(recipe)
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
        fam = _trim_family(plant, recipe.polytope, f"{recipe.path.name}: polytope")
    step = PolytopeStep(ts, plant, trim_family=fam)
    trim = _initial_trim(plant, ss)
    offset = _offsets(cs.offsets, step, plant, trim)
    name = law if law is not None else f"PDC {design.condition}"
    if isinstance(saved, GainSchedule):
        flown = GainScheduledLaw.from_schedule(saved, offset=_plant_offsets(cs.offsets, offset, trim), name=name)
    else:
        flown = PDCLaw(saved if isinstance(saved, VertexBlend) else design, ts, offset=offset, name=name)
    return fly_recipe(recipe, step, ReferenceModel(rs.A_m, rs.B_m, rs.C_m), {name: flown}, trim=trim,
                      progress=progress, t_final_scale=t_final_scale)


def _setup_tables(recipe: Recipe, rs, plant, trim) -> dict[str, tuple[list[str], list[list[object]]]]:
    """(header, rows) of what the report lists about the set-up: the reference
    model, the polytope's box and the actuators (display units)."""
    from .layout import display_unit

    out: dict[str, tuple[list[str], list[list[object]]]] = {}
    out["Reference model (x_m' = A_m x_m + B_m r, y_m = C_m x_m)"] = (
        ["output", "A_m row", "B_m row", "C_m row"],
        [[o, str(np.asarray(rs.A_m)[k].tolist()) if k < len(rs.A_m) else "-",
          str(np.asarray(rs.B_m)[k].tolist()) if k < len(rs.B_m) else "-", str(np.asarray(rs.C_m)[k].tolist())]
         for k, o in enumerate(rs.outputs)])
    poly = recipe.polytope
    if poly is not None and poly.method == "tp":
        rows = []
        for name, (lo, hi) in zip(poly.params, poly.domain, strict=False):
            unit = plant.state_layout.unit(name) if name in plant.state_names else ""
            shown, f = display_unit(unit)
            rows.append([name, f"{lo * f:.6g} .. {hi * f:.6g}", shown or "-"])
        out["Polytope box (premises)"] = (["premise", "range", "unit"], rows)
    if plant.actuators is not None:
        lo, hi = plant.actuators.limits(trim.u)
        rows = []
        for k, spec in enumerate(plant.actuators.specs):
            shown, f = display_unit(plant.input_layout.unit(spec.name))
            rate, rf = display_unit(plant.input_layout.unit(spec.name) + "/s" if plant.input_layout.unit(spec.name)
                                    not in ("", "-") else "1/s")
            rows.append([spec.name, spec.time_constant_s, f"{lo[k] * f:.4g} .. {hi[k] * f:.4g} {shown}",
                         f"{spec.rate_limit * rf:.4g} {rate}", "deviation from trim" if
                         spec.limits_relative_to_trim else "absolute"])
        out["Actuators (at the initial trim)"] = (["input", "lag s", "position limits", "rate limit", "limits on"],
                                                 rows)
    return out


def _slug(name: str) -> str:
    """A file name for a law name ("T1-Q, 10 rad/s" -> "T1-Q_10_rad_s")."""
    import re

    return re.sub(r"[^A-Za-z0-9.-]+", "_", name).strip("_")


def run_design(recipe_path: str | Path, out: str | Path, *, compare: bool = False, progress: bool | None = None,
               t_final_scale: float = 1.0, workers: int = 1) -> DesignRun:
    """plant → polytope → LMI → closed loop → report, writing into ``out``:
    ``report.html``, ``results.json``, ``controller.npz/.json``,
    ``controller.mat``, ``ts_model.npz/.json``, ``weights.png``.

    ``compare`` adds the recipe's [baselines] (gain scheduling, vertex
    blend, other conditions) flown on the same manoeuvres.  ``workers``
    processes run the extra designs and the flights (independent tasks;
    the results do not depend on it; a script using workers > 1 keeps its
    work under ``if __name__ == "__main__":``, see :mod:`tsdesign._parallel`)."""

    from scipy.io import savemat

    from .lmi import frozen_hinf
    from .recipe import baseline_spec, controller_spec, lmi_spec, reference_spec, report_title
    from .report.closed_loop import design_report
    from .sim.laws import GainScheduledLaw, PDCLaw

    final = check_destination(out)
    _check_time_scale(t_final_scale)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    recipe = load_recipe(recipe_path)
    rs = reference_spec(recipe)
    _, ss, _ = check_before_work(recipe, rs)
    ls = lmi_spec(recipe)
    cs = controller_spec(recipe)
    bs = baseline_spec(recipe)
    title = report_title(recipe)
    step = build_polytope(recipe, progress=progress)
    if ls.actuator_lags:  # the design model carries the actuators' first-order lags (polytope/actuators.py)
        step.ts_model = with_actuator_lags(step.ts_model, _lags(step.plant))
    timings["polytope"] = time.perf_counter() - t0
    variant_bounds = {v.name: input_bounds_for(v.input_bounds, step.ts_model, len(rs.A_m), rs.outputs, step.plant,
                                               recipe.path.name) for v in bs.variants}  # checked before any LMI
    variant_weights = {v.name: recipe_weights(recipe, step, v, "baselines.variants")
                       for v in bs.variants}  # checked before any LMI
    t1 = time.perf_counter()
    ref, aug, design = synthesize_recipe(recipe, step, progress=progress)
    timings["lmi"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    fz = frozen_hinf(design, aug, 3)
    frozen = {"points": fz["points"], "max": fz["max"], "median": float(np.median(fz["norms"])),
              "unstable": fz["unstable"]}
    timings["frozen_hinf"] = time.perf_counter() - t1
    plant = step.plant
    trim = _initial_trim(plant, ss)
    offset = _offsets(cs.offsets, step, plant, trim)
    laws: dict[str, Any] = {f"PDC {design.condition}": PDCLaw(design, step.ts_model, offset=offset,
                                                             name=f"PDC {design.condition}")}
    baselines: dict[str, Any] = {}
    extra_designs: dict[str, Any] = {}
    comparison: dict[str, Any] = {f"PDC {design.condition}": {
        "what": design.certifies, "cost": f"{design.n_lmis} LMIs, {design.solve_time_s:.1f} s solve"}}
    if compare:
        from ._parallel import map_tasks
        from .lmi import REGISTRY
        from .lmi.gain_scheduling import gain_schedule, vertex_blend

        t1 = time.perf_counter()
        own_weights = recipe_weights(recipe, step)  # the baselines price errors and inputs as the design does
        if bs.gs_airspeeds_m_s is not None:
            gs = gain_schedule(plant, ref, outputs=list(rs.outputs), airspeeds_m_s=bs.gs_airspeeds_m_s,
                               altitudes_m=bs.gs_altitudes_m, effort_weight=ls.effort_weight, progress=progress,
                               **own_weights)
            gs_law = GainScheduledLaw.from_schedule(gs, offset=_plant_offsets(cs.offsets, offset, trim),
                                                    name="gain scheduling")
            laws["gain scheduling"] = gs_law
            extra_designs["gain scheduling"] = gs
            baselines["gain scheduling"] = gs.as_dict()
            comparison["gain scheduling"] = {
                "what": "LTI H-infinity (BRL, 5 % back-off) at level trims on a (V, h) grid, multilinear "
                        "interpolation; frozen points only",
                "cost": f"{gs.gamma.size} LTI designs, {gs.wall_time_s:.1f} s"}
        if bs.vertex_blend:
            vb = vertex_blend(step.ts_model, ref, outputs=list(rs.outputs), effort_weight=ls.effort_weight,
                              **own_weights)
            laws["vertex blend"] = PDCLaw(vb, step.ts_model, offset=offset, name="vertex blend")
            extra_designs["vertex blend"] = vb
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
                extra_designs[name] = d2
        _constraint_costs(extra, extra_done, reweighted, design, ls, comparison, baselines)
        timings["baselines"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    runs = fly_recipe(recipe, step, ref, laws, trim=trim, progress=progress, t_final_scale=t_final_scale,
                      workers=workers)
    timings["closed_loop"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    run = DesignRun(recipe, step, aug, design, runs, timings, baselines=baselines)
    with output_folder(final) as out:  # complete or not at all (tsdesign/_outputs.py)
        paths = write_polytope_outputs(step, out)
        paths["controller"] = design.save(out / "controller")
        for name, d2 in extra_designs.items():  # every law of a comparison, re-flyable by `tsdesign simulate --law`
            paths[f"controller {name}"] = d2.save(out / "controllers" / _slug(name))
        mat = {"K": np.stack(design.K), "N": np.stack(design.N), "gamma": design.gamma,
               "A_vertices": step.ts_model.A, "B_vertices": step.ts_model.B,
               "A_m": rs.A_m, "B_m": rs.B_m, "C_m": rs.C_m, "mu": design.mu if design.mu is not None else np.nan}
        savemat(out / "controller.mat", mat)
        paths["mat"] = out / "controller.mat"
        summary = {"recipe": recipe.name, "plant": recipe.plant.aircraft, "vertices": step.ts_model.n_vertices,
                   "condition": design.condition, "gamma": design.gamma, "mu": design.mu,
                   "effort weight": ls.effort_weight, "offsets (eq. 14)": cs.offsets,
                   "initial trim": f"V = {ss.initial_airspeed_m_s} m/s, h = {ss.initial_altitude_m} m",
                   "manoeuvres": ", ".join(runs)}
        setup = _setup_tables(recipe, rs, step.plant, trim)
        weights_png = (out / "weights.png").read_bytes() if (out / "weights.png").exists() else None
        timings["report"] = time.perf_counter() - t1
        timings["total"] = time.perf_counter() - t0
        paths["report"] = design_report(out / "report.html", title=title, summary=summary, design=design,
                                        polytope_summary=step.summary(), weights_png=weights_png, runs=runs,
                                        frozen=frozen, timings=timings, comparison=comparison if compare else None,
                                        setup=setup)
        res = run.results()
        res["frozen_hinf"] = frozen
        (out / "results.json").write_text(dumps(res))
        paths["results"] = out / "results.json"
    run.paths = {k: final / Path(p).relative_to(out) for k, p in paths.items()}
    return run

