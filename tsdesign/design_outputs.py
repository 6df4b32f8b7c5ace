"""What ``tsdesign design`` and ``tsdesign compare`` write: the TS model and its weights,
the controllers (one file per law, and an index of which file holds which law), the MATLAB export, the
report and ``results.json`` (complete or not at all: :mod:`tsdesign._outputs`)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ._json import dumps
from .recipe import Recipe
from .stages import PolytopeStep, engineering_verdict

__all__ = ["LAW_INDEX_FORMAT", "SAVED_KINDS", "saved_kind", "setup_tables", "write_design", "write_laws",
           "write_polytope_outputs", "write_saved_flight"]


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


def setup_tables(recipe: Recipe, rs, plant, trim) -> dict[str, tuple[list[str], list[list[object]]]]:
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


def design_scope(recipe, step, design, *, saved: bool = False):
    """What the certificate of a recipe's design covers beside what its flights include
    (:class:`~tsdesign.report.scope.Scope`); ``step`` needs ``tp``, ``ts_model`` and ``plant``
    (``saved``: the TS model of a saved folder, whatever made it)."""
    from .report.scope import Scope, coverage_phrase

    ls = recipe.require("lmi")
    kind = "saved TS model" if saved else "TP polytope" if step.tp is not None else "sector-nonlinearity model"
    acts = step.plant.actuators
    flown = ("first-order lags, position and rate limits (anti-windup "
             f"'{recipe.controller.anti_windup}')") if acts is not None else "none"
    constraints = "; ".join(_constraint_phrase(k, v) for k, v in (design.constraints or {}).items()
                            if design is not None)
    exogenous = "the references r"
    if ls.disturbance:
        exogenous = (f"the references r and the disturbances w = ({', '.join(ls.disturbance)}) of [lmi.disturbance]: "
                     "gamma bounds the frozen loops' gain from [r; w] to z")
        if ls.h2_bound is not None:
            exogenous += f"; the H2 norm from w to z at most {ls.h2_bound:g}"
    sampling = {}
    obs = recipe.controller.observer
    if obs is not None:
        sampling["law_reads"] = (f"the measured states {', '.join(obs.measured)} and an observer's estimate of the "
                                 f"others (decay {obs.decay_rad_s:g} rad/s, docs/observer.md); a gain schedule reads "
                                 "its states true")
    if ls.sample_time_s is not None:
        sampling["design_sampling"] = (f"sampled every {ls.sample_time_s:g} s with a zero-order hold (the sampled TS "
                                       "model); no computation delay")
    if recipe.controller.sample_time_s is not None:
        sampling["flown_sampling"] = (f"evaluated every {recipe.controller.sample_time_s:g} s and held (zero-order "
                                      "hold); no computation delay")
    return Scope(certifies=design.certifies if design is not None else None,
                 model=f"the {kind}, {step.ts_model.n_vertices} vertices, in its premises' box",
                 plant=f"the nonlinear {recipe.plant.aircraft} aircraft", actuator_lags=ls.actuator_lags,
                 flown_actuators=flown, constraints=constraints, exogenous=exogenous,
                 design_dispersions=coverage_phrase(design.constraints if design is not None else None), **sampling)


def _constraint_phrase(key: str, v: dict[str, Any]) -> str:
    """One design constraint of the record, in the scope table's words (its numbers; a command weight's
    transfer function)."""
    if key == "command_weights":
        return f"{key}: " + ", ".join(f"{w['input']}: {w['transfer']}" for w in v.get("weights", []))
    return f"{key}: " + ", ".join(f"{a} = {b}" for a, b in v.items() if isinstance(b, int | float))


LAW_INDEX_FORMAT = "tsdesign.controllers/1"
SAVED_KINDS = ("design", "gain schedule", "vertex blend")


def saved_kind(law) -> str:
    """What a saved law is (``controllers/index.json``'s "kind"): a Design, a GainSchedule or a VertexBlend."""
    from .lmi import Design, GainSchedule, VertexBlend

    for kind, cls in zip(SAVED_KINDS, (Design, GainSchedule, VertexBlend), strict=True):
        if isinstance(law, cls):
            return kind
    raise TypeError(f"not a savable law: {type(law).__name__}")


def write_laws(folder: Path, designs: dict[str, Any]) -> dict[str, Path]:
    """Every law of ``designs`` (name -> Design, GainSchedule or VertexBlend) into ``folder``, one
    file stem per name (:func:`~tsdesign.stages.law_files`), and ``index.json``: which file holds
    which law, and its kind (``tsdesign simulate --law NAME`` reads it,
    :func:`tsdesign.design.saved_law`).  Returns the paths ("controller NAME", "controllers index")."""
    from .stages import law_files

    if not designs:
        return {}
    stems = law_files(designs)
    paths, index = {}, []
    for name, law in designs.items():
        paths[f"controller {name}"] = law.save(folder / stems[name])
        index.append({"name": name, "file": paths[f"controller {name}"].name, "kind": saved_kind(law)})
    (folder / "index.json").write_text(dumps({"format": LAW_INDEX_FORMAT, "laws": index}, indent=1))
    paths["controllers index"] = folder / "index.json"
    return paths


def write_design(out: Path, run, *, compare: bool, timings: dict[str, float], t0: float) -> dict[str, Path]:
    """Everything of a :class:`~tsdesign.design.DesignRun` into the (temporary) folder ``out``:
    the polytope's files, ``controller.npz/.json`` (the design), ``controllers/`` (every other
    law of a comparison, re-flyable by ``tsdesign simulate --law``), ``controller.mat``,
    ``report.html`` and ``results.json``; returns the paths by what they hold."""
    import time

    from scipy.io import savemat

    from .report.closed_loop import design_report

    t1 = time.perf_counter()
    recipe, step, synth, laws = run.recipe, run.polytope, run.synthesis, run.comparison
    design, rs, ls, cs = synth.design, recipe.require("reference"), recipe.require("lmi"), recipe.controller
    ss = recipe.require("simulation")
    paths = write_polytope_outputs(step, out)
    paths["controller"] = design.save(out / "controller")
    paths.update(write_laws(out / "controllers", laws.designs))
    mat = {"K": np.stack(design.K), "N": np.stack(design.N), "gamma": design.gamma,
           "A_vertices": step.ts_model.A, "B_vertices": step.ts_model.B,
           "A_m": rs.A_m, "B_m": rs.B_m, "C_m": rs.C_m, "mu": design.mu if design.mu is not None else np.nan}
    savemat(out / "controller.mat", mat)
    paths["mat"] = out / "controller.mat"
    summary = {"recipe": recipe.name, "plant": recipe.plant.aircraft, "vertices": step.ts_model.n_vertices,
               "condition": design.condition, "gamma": design.gamma, "mu": design.mu,
               "effort weight": ls.effort_weight, "offsets (eq. 14)": cs.offsets,
               "initial trim": f"V = {ss.initial_airspeed_m_s} m/s, h = {ss.initial_altitude_m} m",
               "manoeuvres": ", ".join(run.runs)}
    setup = setup_tables(recipe, rs, step.plant, run.trim)
    weights_png = (out / "weights.png").read_bytes() if (out / "weights.png").exists() else None
    timings["report"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    res = run.results()
    res["frozen_hinf"] = synth.frozen
    t2 = time.perf_counter()
    corners = [(c.label, c.augmented) for c in step.covered]
    res["engineering"], res["noise_to_command"] = engineering_verdict(design, synth.augmented, step.ts_model,
                                                                      step.plant, recipe, run.estimator, corners)
    if compare:
        res["comparison_engineering"] = comparison_verdicts(laws, synth, step, recipe, run.estimator)
    timings["engineering"] = time.perf_counter() - t2
    if run.estimator is not None:
        res["observer"] = run.estimator.observer.as_dict()
    paths["report"] = design_report(out / "report.html", title=recipe.title, summary=summary, design=design,
                                    polytope_summary=step.summary(), weights_png=weights_png, runs=run.runs,
                                    frozen=synth.frozen, timings=timings,
                                    comparison=laws.comparison if compare else None, setup=setup,
                                    augmented=synth.augmented, frozen_poles=synth.frozen_poles,
                                    scope=design_scope(recipe, step, design), results=res,
                                    engineering=(res["engineering"], res["noise_to_command"]))
    (out / "results.json").write_text(dumps(res))
    paths["results"] = out / "results.json"
    return paths


def comparison_verdicts(laws, synth, step, recipe, estimator=None) -> dict[str, Any]:
    """The engineering verdict's worst all-loop figures of every compared law with vertex gains (the
    other conditions, the variants, the vertex blend; :func:`~tsdesign.stages.engineering_verdict`
    on the same frozen points); a gain schedule's loops are its grid points' own designs, not
    analysed here (said in the record)."""
    out: dict[str, Any] = {}
    for name, d in laws.designs.items():
        if not hasattr(d, "K") or not isinstance(getattr(d, "K", None), list):
            out[name] = {"note": "a gain schedule: its frozen loops are its grid points' LTI designs (not analysed "
                                 "here)"}
            continue
        try:
            eng, _ = engineering_verdict(d, synth.augmented, step.ts_model, step.plant, recipe, estimator)
        except ValueError as exc:  # a law the verdict cannot read (a non-PDC design's X(β)): say why
            out[name] = {"note": f"not analysed: {exc}"}
            continue
        out[name] = {b: {k: eng["worst"][b][k] for k in ("gain_margin_db", "phase_margin_deg", "disk_margin_db",
                                                         "delay_margin_s")}
                     for b in ("all actuators", "all sensors") if b in eng["worst"]}
    return out


def _saved_model_text(ts) -> str:
    """A saved TS model in a few lines (its vertices, premises and box)."""
    box = ", ".join(f"{n} {lo:.4g}..{hi:.4g}" for n, (lo, hi) in zip(ts.premise_names, ts.bounds, strict=True))
    return (f"saved TS model: {ts.n_vertices} vertices, states {list(ts.state_names)}, inputs "
            f"{list(ts.input_names)}; premises {box or 'none'}")


def write_saved_flight(out: Path, flight, folder: Path) -> dict[str, Path]:
    """``tsdesign simulate RECIPE FOLDER --out DIR``: ``results.json`` (the metrics of every run)
    and ``report.html`` (the flights, the law's certificate when it has one) into the (temporary)
    folder ``out``; returns the paths."""
    from .report.closed_loop import design_report

    recipe = flight.recipe
    rs, ss = recipe.require("reference"), recipe.require("simulation")
    results = {"recipe": recipe.name, "recipe_file": str(recipe.path), "controller_folder": str(folder),
               "law": flight.law, "manoeuvres": {man: {k: v.metrics() for k, v in laws.items()}
                                                 for man, laws in flight.runs.items()}}
    (out / "results.json").write_text(dumps(results))
    summary = {"recipe": recipe.name, "controller folder": str(folder), "law": flight.law,
               "plant": recipe.plant.aircraft, "vertices": flight.ts_model.n_vertices,
               "initial trim": f"V = {ss.initial_airspeed_m_s} m/s, h = {ss.initial_altitude_m} m",
               "manoeuvres": ", ".join(flight.runs)}
    plant = recipe.plant.build()
    report = design_report(out / "report.html", title=f"{recipe.title}: {flight.law} flown from {folder.name}",
                           summary=summary, design=flight.design, polytope_summary=_saved_model_text(flight.ts_model),
                           weights_png=None,
                           runs=flight.runs, frozen=None, timings=flight.timings,
                           setup=setup_tables(recipe, rs, plant, flight.trim),
                           scope=design_scope(recipe, SimpleNamespace(tp=None, ts_model=flight.ts_model, plant=plant),
                                              flight.design, saved=True))
    return {"results": out / "results.json", "report": report}
