"""``tsdesign landing``: design the recipe's law, fly its nominal landings and
a Monte Carlo campaign over the CALC dispersions, write the report.

Writes into ``out`` (complete or not at all): ``report.html``,
``results.json`` (the campaign, the violation table, the design, the three
worst runs re-flown by the single-run runtime),
``runs.csv`` (one row per run: parameters, outcome, touchdown values) and
``controller.npz/.json`` + ``ts_model.npz/.json``.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._json import dumps
from ._outputs import check_destination, output_folder
from .errors import ModelDefinitionError
from .landing.baseline import height_grid_model
from .landing.benchmark import CALC_WIND_STEPS, FT_M, KT_M_S, PARAMETER_KEYS, REQUIREMENTS, calc_case, nominal
from .landing.calc_baseline import CalcBaseline
from .landing.calc_risk import calc_risks
from .landing.campaign import DEFAULT_BATCH_SIZE, check_campaign, run_campaign
from .landing.flight import OUTPUTS, AutolandDesign, fly_landing, glide_reference_problem
from .landing.protocol import describe as describe_protocol
from .landing.risk import violation_table
from .lmi.gain_scheduling import vertex_blend
from .parallel import map_tasks
from .recipe import load_recipe
from .report.landing import landing_report, worst_runs
from .stages import actuator_lags, design_polytope, ordered_weights, recipe_estimator, synthesize_recipe, unit_lookup

__all__ = ["analyze_baseline", "design_autoland", "design_baseline", "run_landing", "nominal_cases"]


def nominal_cases(channel: str, turbulence: str = "none",
                  protocol: str = "tsdesign") -> list[tuple[str, dict[str, Any], dict[str, Any]]]:
    """The landings the report shows beside the campaign, as (case, parameters, the approach's
    settings it changes): the nominal one, 15 kt of headwind and, where the plant flies the lateral
    axis, 15 kt of crosswind (from the left), in still air; with the recipe's turbulence
    (other than "none") the nominal and the crosswind landing again in it (seeds 1 and 2).
    Under a benchmark protocol ("calc", "calc-true-states") also [CALC] §3's deterministic cases
    from its start (:func:`~.landing.benchmark.calc_case`): the wind steps
    (:data:`~.landing.benchmark.CALC_WIND_STEPS`) in otherwise still air, and 30 kt of headwind with
    20 kt of crosswind in the benchmark's turbulence (seed 3; the ILS noise the protocol flies)."""
    still = {"turbulence": "none"}
    cases = [("nominal (150 t, 21 %, no wind)", nominal(), still),
             ("15 kt headwind", nominal(headwind_m_s=15.0 * KT_M_S), still)]
    if channel == "runway":
        cases.append(("15 kt crosswind", nominal(crosswind_m_s=15.0 * KT_M_S), still))
    if turbulence != "none":
        cases.append((f"nominal, {turbulence} turbulence", nominal(disturbance_seed=1), {"turbulence": turbulence}))
        if channel == "runway":
            cases.append((f"15 kt crosswind, {turbulence} turbulence",
                          nominal(crosswind_m_s=15.0 * KT_M_S, disturbance_seed=2), {"turbulence": turbulence}))
    if protocol != "tsdesign":
        lateral = channel == "runway"
        cases.append(("CALC wind steps (-8, +5, +1 m/s on x, y, z at 30, 50, 70 s)", calc_case(lateral=lateral),
                      {"turbulence": "none", "wind_steps": CALC_WIND_STEPS}))
        cases.append(("CALC 30 kt headwind, 20 kt crosswind, turbulence and ILS noise",
                      calc_case(headwind_m_s=30.0 * KT_M_S, crosswind_m_s=20.0 * KT_M_S if lateral else 0.0,
                                disturbance_seed=3, lateral=lateral), {"turbulence": "calc"}))
    return cases


# runs.csv: the run's parameters, its outcome, the longitudinal requirements' quantities (REQUIREMENTS) and
# the pitch, the lateral requirements' quantities, then the rest (the column order runs.csv has always had)
CSV_FIELDS = ("run", *nominal(), "status", "converged", *(r.quantity for r in REQUIREMENTS if not r.lateral),
              "pitch_rad", *(r.quantity for r in REQUIREMENTS if r.lateral), "outside_fraction", "wall_s")
# then the benchmark's columns, in its units: the run's dispersions and its six outputs (the main gear's)
BENCHMARK_FIELDS = ("wx33_kt", "wy33_kt", "mass_t", "isa_deviation_degC", "runway_altitude_ft", "runway_slope_percent",
                    "loc_displacement_uA", "approach_speed_m_s", "htp60_m", "xtp_m", "vztp_ft_s", "ytp_m", "phi_deg",
                    "sstp_deg")


def benchmark_columns(record: dict[str, Any]) -> dict[str, Any]:
    """runs.csv's benchmark columns of a run's record (:data:`BENCHMARK_FIELDS`; the parameters a
    draw does not set are left empty: e.g. the runway altitude of the "campaign" dispersions)."""
    def get(key, factor=1.0):
        v = record.get(key)
        return None if v is None else v * factor

    return {"wx33_kt": get("headwind_m_s", 1.0 / KT_M_S), "wy33_kt": get("crosswind_m_s", 1.0 / KT_M_S),
            "mass_t": get("mass_kg", 1e-3), "isa_deviation_degC": get("isa_deviation_degC"),
            "runway_altitude_ft": get("runway_elevation_m", 1.0 / FT_M),
            "runway_slope_percent": get("runway_slope", 100.0),
            "loc_displacement_uA": get("loc_displacement_uA"), "approach_speed_m_s": get("approach_speed_m_s"),
            **{k: record.get(k) for k in BENCHMARK_FIELDS[8:]}}


def design_autoland(recipe_path: str | Path, *, progress: bool | None = None,
                    protocol: str | None = None) -> tuple[AutolandDesign, Any]:
    """(the picklable landing bundle, the recipe) of an autoland recipe, flown under ``protocol``
    (None: the recipe's; :mod:`tsdesign.landing.protocol`)."""
    bundle, recipe, _, _ = _design(recipe_path, progress, protocol=protocol)
    return bundle, recipe


def design_baseline(recipe, bundle: AutolandDesign, plant) -> AutolandDesign | None:
    """The recipe's classical gain-scheduled baseline (``[landing.baseline]``;
    :mod:`tsdesign.landing.baseline`) as a landing bundle beside ``bundle``: one LTI H∞
    design per operating point with the recipe's reference model, weights, actuator lags
    and pole region, flown with the same guidance; None when the recipe has none."""
    spec = recipe.landing_baseline
    if spec is None:
        return None
    if spec.kind == "calc":
        if bundle.channel != "runway":
            raise ModelDefinitionError(f"{recipe.path.name}: field 'landing.baseline.kind': the benchmark's baseline "
                                       f"flies the 6-DOF channel 'runway', got {bundle.channel!r}")
        return dataclasses.replace(bundle, design=CalcBaseline(), ts_model=None, anti_windup="none",
                                   info={"name": "the benchmark's classical autoland ([CALC] section 5)",
                                         "runs": spec.runs})
    ls, rs = recipe.require("lmi"), recipe.require("reference")
    grid = height_grid_model(plant, spec, recipe.polytope.trim_flight_path_rad,
                             actuator_lags(plant) if ls.actuator_lags else None)
    blend = vertex_blend(grid, bundle.reference, outputs=list(rs.outputs), effort_weight=ls.effort_weight,
                         margin=None, solver=ls.solver,
                         output_weights=ordered_weights(ls.output_weights, rs.outputs, recipe.path.name, "lmi"),
                         input_weights=ordered_weights(ls.input_weights, grid.input_names, recipe.path.name, "lmi",
                                                       "input_weights", "inputs"),
                         pole_region=ls.pole_region)
    info = {"airspeed_m_s": spec.airspeed_m_s, "heights_m": list(spec.heights_m), "runs": spec.runs}
    return dataclasses.replace(bundle, design=blend, ts_model=grid, info=info)


def with_crosswind_range(settings, crosswind_max_kt: float):
    """``settings`` with the "calc" draws' crosswind clipped to ±``crosswind_max_kt`` (refused for the
    unclipped "campaign" draws)."""
    if settings.dispersions != "calc":
        raise ModelDefinitionError(f"--crosswind-max-kt {crosswind_max_kt:g}: widens the range of the 'calc' "
                                   f"dispersions; this campaign draws {settings.dispersions!r} (unclipped)")
    return dataclasses.replace(settings, crosswind_max_kt=float(crosswind_max_kt))


def convergence_reference():
    """The reference model a law without one is flown with: first order, 5 s on u, h and y and 2 s
    on ψ (the 6-DOF recipe's).  The guidance's references pass through it only for the
    integration's convergence check, which compares step-halved runs on y − y_m."""
    from .lmi import ReferenceModel

    a = np.diag([-0.2, -0.2, -0.2, -0.5])
    return ReferenceModel(a, -a, np.eye(4))


def law_states(recipe) -> list[str]:
    """The states the recipe's law will read (its TS model's: the design plant's states, with the
    actuators' positions where the design carries their lags; with ``[controller] observer`` its
    measured states, the others estimated from them), known before the design."""
    from .polytope.actuators import POSITION_SUFFIX

    plant = recipe.plant.build()
    names = list(plant.state_names)
    if recipe.require("landing").law == "calc-baseline":
        return []  # it reads its measured signals (calc_baseline.SIGNALS), no state
    if recipe.controller.observer is not None:  # it reads the measured states; the observer estimates the others
        return list(recipe.controller.observer.measured)
    if recipe.require("lmi").actuator_lags:
        names += [u + POSITION_SUFFIX for u in plant.input_names if actuator_lags(plant).get(u, 0.0) > 0]
    return names


def landing_settings(recipe, *, protocol: str | None = None, dispersions: str | None = None):
    """The recipe's ``[landing]`` with a protocol and dispersions asked for on the command line
    (:func:`tsdesign.landing.protocol.with_protocol`), refused where they contradict each other or
    where protocol "calc"'s measured-output rule refuses the law (naming the signals it reads)."""
    from .landing.protocol import unmeasured_signals, with_protocol

    settings = recipe.require("landing")
    if protocol is not None:
        settings = with_protocol(settings, protocol)
    if dispersions is not None:
        if settings.protocol != "tsdesign" and dispersions != settings.dispersions:
            raise ModelDefinitionError(f"--dispersions {dispersions}: protocol {settings.protocol!r} disperses "
                                       f"the runs by {settings.dispersions!r}")
        settings = dataclasses.replace(settings, dispersions=dispersions)
    why = glide_reference_problem(settings)
    if why is not None:
        raise ModelDefinitionError(f"{recipe.path.name}: {why}")
    if settings.protocol == "calc":
        missing = ([] if settings.law == "calc-baseline" else
                   unmeasured_signals(law_states(recipe), settings))
        if missing:
            raise ModelDefinitionError(f"{recipe.path.name}: refused under protocol 'calc' (the measured-output rule, "
                                       f"docs/a310_benchmark.md section 4): the law reads {'; '.join(missing)}; "
                                       "protocol 'calc-true-states' flies the same environment without the rule")
    return settings


def _design(recipe_path: str | Path, progress: bool | None, *, protocol: str | None = None,
            dispersions: str | None = None) -> tuple[AutolandDesign, Any, Any, Any]:
    recipe = load_recipe(recipe_path)
    if recipe.landing is None:
        raise ModelDefinitionError(f"{recipe.path.name}: section [landing] is missing (the approach to fly)")
    channel = recipe.plant.channel
    recipe.plant.landing_channel()  # the plant's channel has a flight model (or a clear error)
    if channel not in OUTPUTS:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'plant.channel': tsdesign landing guides the channels "
                                   f"{sorted(OUTPUTS)}, got {channel!r}")
    settings = landing_settings(recipe, protocol=protocol, dispersions=dispersions)
    if settings.law == "calc-baseline":
        if channel != "runway":
            raise ModelDefinitionError(f"{recipe.path.name}: field 'landing.law': the benchmark's baseline flies the "
                                       f"6-DOF channel 'runway', got {channel!r}")
        bundle = AutolandDesign(CalcBaseline(), None, convergence_reference(), recipe.plant.aircraft, settings,
                                anti_windup="none", channel=channel,
                                info={"law": "the benchmark's classical autoland ([CALC] section 5)"})
        return bundle, recipe, None, None
    rs = recipe.require("reference")
    if tuple(rs.outputs) != OUTPUTS[channel]:
        raise ModelDefinitionError(f"{recipe.path.name}: field 'reference.outputs' must be {list(OUTPUTS[channel])} "
                                   f"for the guidance of channel {channel!r}, got {list(rs.outputs)}")
    ls, cs = recipe.require("lmi"), recipe.controller
    step = design_polytope(recipe, progress=progress)
    estimator = recipe_estimator(recipe, step.ts_model, step.plant)  # [controller] observer, before the law's LMIs
    ref, aug, design = synthesize_recipe(recipe, step, progress=progress, estimator=estimator)
    weights = {"effort_weight": ls.effort_weight, "input_weights": ls.input_weights or {},
               "output_weights": ls.output_weights or {}, "actuator_lags": ls.actuator_lags}
    info: dict[str, Any] = {"weights": weights}
    if estimator is not None:
        info["observer"] = estimator.observer.as_dict()
    bundle = AutolandDesign(design, step.ts_model, ref, recipe.plant.aircraft, settings, cs.anti_windup,
                            cs.tracking_time_s, info=info, channel=channel, estimator=estimator)
    return bundle, recipe, step, aug


def _fly_case(bundle: AutolandDesign, params: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """A nominal case: the landing ``params`` with the recipe's approach, ``changes`` replacing its settings."""
    settings = dataclasses.replace(bundle.settings, **changes)
    return fly_landing(dataclasses.replace(bundle, settings=settings), params, metrics=True)


def _engineering(bundle: AutolandDesign, recipe, step, aug):
    """The law's frozen-loop margins and noise to command (tsdesign.stages.engineering_verdict) at
    the TS model's vertices and box centre, on the augmented model it was designed on."""
    from .stages import engineering_verdict

    corners = [(c.label, c.augmented) for c in step.covered]
    return engineering_verdict(bundle.design, aug, bundle.ts_model, step.plant, recipe, bundle.estimator,
                               corners=corners, glide_reference=bundle.settings.glide_reference)


def _loop_verdict(bundle: AutolandDesign):
    """(engineering, noise to command) of a law without a design model (the benchmark's baseline): its
    landing loop linearised along the approach (:func:`tsdesign.landing.linearized.loop_verdict`); None
    for another."""
    from .landing.linearized import loop_verdict

    return loop_verdict(bundle) if isinstance(bundle.design, CalcBaseline) else None


def analyze_baseline(recipe_path: str | Path) -> tuple[Any, dict[str, Any], list[dict[str, Any]]]:
    """``tsdesign analyze RECIPE`` of a recipe that flies the benchmark's baseline (``law =
    "calc-baseline"``): (the recipe, its verdict on the landing loop linearised along the approach and
    its noise-to-command table, :func:`tsdesign.landing.linearized.loop_verdict`)."""
    bundle, recipe, _, _ = _design(recipe_path, False)
    verdict = _loop_verdict(bundle)
    if verdict is None:
        raise ModelDefinitionError(f"{recipe.path}: its law is a TS/LMI design: tsdesign analyze RECIPE CONTROLLER "
                                   "takes the folder of its saved controller")
    return recipe, *verdict


def _fly_kept(bundle: AutolandDesign, params: dict[str, Any]) -> dict[str, Any]:
    """A landing re-flown with its trajectory (the report's worst runs)."""
    return fly_landing(bundle, params, keep_trajectory=True)


def run_landing(recipe_path: str | Path, out: str | Path, *, runs: int = 100, seed: int = 0, workers: int = 1,
                scheduler: str | None = None, batch_size: int = DEFAULT_BATCH_SIZE,
                progress: bool | None = None, dispersions: str | None = None,
                limits: dict[str, float] | None = None, protocol: str | None = None,
                crosswind_max_kt: float | None = None) -> dict[str, Any]:
    """Design, fly the nominal landings (no wind; 15 kt of headwind) and the
    campaign, write the outputs (module docstring); returns results.json's content.
    ``dispersions`` replaces the recipe's ``landing.dispersions`` ("campaign" or "calc");
    ``limits`` fixes parameters in every campaign run (a limit-risk campaign: its risks are read
    against Table 6's limit thresholds); ``protocol`` replaces the recipe's ``landing.protocol``
    (:mod:`tsdesign.landing.protocol`); ``crosswind_max_kt`` widens the "calc" draws' crosswind range
    (the average risk at a crosswind level, the benchmark's step 1)."""
    from .landing.benchmark import DISPERSION_SETS, check_limits
    from .landing.protocol import PROTOCOLS

    if not (isinstance(seed, int) and seed >= 0):
        raise ModelDefinitionError(f"--seed must be an integer >= 0, got {seed!r}")
    if dispersions is not None and dispersions not in DISPERSION_SETS:
        raise ModelDefinitionError(f"--dispersions must be one of {DISPERSION_SETS}, got {dispersions!r}")
    if protocol is not None and protocol not in PROTOCOLS:
        raise ModelDefinitionError(f"--protocol must be one of {PROTOCOLS}, got {protocol!r}")
    check_limits(dict(limits or {}))
    check_campaign(runs, batch_size, workers, scheduler)  # before the design (a scheduler that does not answer...)
    final = check_destination(out)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    bundle, recipe, step, aug = _design(recipe_path, progress, protocol=protocol, dispersions=dispersions)
    if limits:
        bundle = dataclasses.replace(bundle, settings=dataclasses.replace(bundle.settings,
                                                                          limits=tuple(sorted(limits.items()))))
    if crosswind_max_kt is not None:
        bundle = dataclasses.replace(bundle, settings=with_crosswind_range(bundle.settings, crosswind_max_kt))
    timings["design"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    engineering = (_loop_verdict(bundle) or (None, [])) if step is None else _engineering(bundle, recipe, step, aug)
    timings["engineering"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    # the nominal cases and the worst runs are independent single-run flights: on the campaign's
    # local workers when it has them (spawned processes; the same records in the same order)
    local = workers if scheduler is None else 1
    cases = nominal_cases(bundle.channel, bundle.settings.turbulence, bundle.settings.protocol)
    nom = map_tasks(_fly_case, [(bundle, p, changes) for _, p, changes in cases], workers=local, progress=progress,
                    desc="nominal landings", names=[c for c, _, _ in cases])
    for r, (case, _, changes) in zip(nom, cases, strict=True):
        r["case"], r["turbulence"] = case, changes["turbulence"]
        if changes.get("wind_steps"):
            r["wind_steps"] = [list(step) for step in changes["wind_steps"]]
    timings["nominal"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    camp = run_campaign(bundle, runs, seed, workers=workers, scheduler=scheduler, batch_size=batch_size,
                        progress=progress)
    timings["campaign"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    drawn = set(PARAMETER_KEYS) | {"run"}  # a run's parameters (its record also holds its outcome)
    again = [(bundle, {k: v for k, v in r.items() if k in drawn}) for r in worst_runs(camp["runs"])]
    worst = map_tasks(_fly_kept, again, workers=local, progress=progress, desc="worst runs re-flown")
    timings["worst runs re-flown"] = time.perf_counter() - t1
    baseline = None
    t1 = time.perf_counter()
    gs = design_baseline(recipe, bundle, None if step is None else step.plant)
    if gs is not None:
        timings["baseline design"] = time.perf_counter() - t1
        t1 = time.perf_counter()
        n_gs = runs if gs.info["runs"] is None else min(runs, gs.info["runs"])
        gs_camp = run_campaign(gs, n_gs, seed, workers=workers, scheduler=scheduler, batch_size=batch_size,
                               progress=progress)
        timings["baseline campaign"] = time.perf_counter() - t1
        baseline = {"name": gs.info.get("name", "classical gain schedule (independent LTI H-inf designs "
                                                  "interpolated in h)"),
                    "settings": gs.info, "design": gs.design.as_dict(), "runs": n_gs,
                    "violations": violation_table(gs_camp["runs"]), "campaign": gs_camp["runs"],
                    "engineering": (_loop_verdict(gs) or (None, None))[0]}
    results = {"recipe": recipe.name, "seed": seed, "runs": runs,
               "design": {**bundle.design.as_dict(), **bundle.info},
               "approach": dataclasses.asdict(bundle.settings),
               "nominal": nom, "violations": violation_table(camp["runs"]),
               "calc_risks": calc_risks(camp["runs"], step="limit" if limits else "average"),
               "protocol": describe_protocol(bundle.settings),
               "campaign": camp["runs"],
               "requirements": [r.as_dict() for r in REQUIREMENTS], "timings_s": timings,
               "workers": workers, "scheduler": scheduler,
               "worst_runs_reflown": [{k: v for k, v in w.items() if k != "trajectory"} for w in worst],
               "baseline": baseline,
               "engineering": engineering[0], "noise_to_command": engineering[1]}
    with output_folder(final) as tmp:
        bundle.design.save(tmp / "controller")
        if bundle.ts_model is not None:
            bundle.ts_model.save(tmp / "ts_model")
        with (tmp / "runs.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=CSV_FIELDS + BENCHMARK_FIELDS, extrasaction="ignore")
            w.writeheader()
            for r in camp["runs"]:
                row = {**{k: r.get(k) for k in CSV_FIELDS}, **benchmark_columns(r)}
                w.writerow({k: ("" if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()})
        timings["total"] = time.perf_counter() - t0
        landing_report(tmp / "report.html", title=recipe.title, campaign=camp, nominal=nom,
                       design=bundle.design, timings=timings, seed=seed, worst=worst, baseline=baseline,
                       law_info=bundle.info, turbulence=bundle.settings.turbulence,
                       ils_noise_ua=bundle.settings.ils_noise_ua, ils_filter_s=bundle.settings.ils_filter_s,
                       lead=bundle.settings.lead, premises=bundle.settings.premises,
                       wind_profile=bundle.settings.wind_profile, engineering=engineering,
                       unit_of=None if step is None else unit_lookup(step.plant), risks=results["calc_risks"],
                       dispersions=bundle.settings.dispersions, limits=bundle.settings.limits,
                       settings=bundle.settings)
        (tmp / "results.json").write_text(dumps(results))
    return results



def run_crosswind(recipe_path: str | Path, out: str | Path, *, runs: int = 200, seed: int = 0, workers: int = 1,
                  scheduler: str | None = None, batch_size: int = DEFAULT_BATCH_SIZE, protocol: str | None = None,
                  levels=None, progress: bool | None = None) -> dict[str, Any]:
    """``tsdesign crosswind``: the crosswind capability of the recipe's law
    (:func:`tsdesign.landing.crosswind.crosswind_capability`), written as ``results.json``
    (``crosswind_capability_kt``) and ``report.html`` (the risks against the crosswind)."""
    from .landing.crosswind import CROSSWIND_LEVELS_KT, crosswind_capability
    from .report.crosswind import crosswind_report

    if not (isinstance(seed, int) and seed >= 0):
        raise ModelDefinitionError(f"--seed must be an integer >= 0, got {seed!r}")
    check_campaign(runs, batch_size, workers, scheduler)
    final = check_destination(out)
    t0 = time.perf_counter()
    bundle, recipe, _, _ = _design(recipe_path, progress, protocol=protocol)
    res = crosswind_capability(bundle, runs=runs, seed=seed, levels=levels or CROSSWIND_LEVELS_KT, workers=workers,
                               scheduler=scheduler, batch_size=batch_size, progress=progress)
    results = {"recipe": recipe.name, "law": bundle.design.as_dict().get("name", bundle.settings.law),
               "protocol": describe_protocol(bundle.settings), **res, "wall_s": time.perf_counter() - t0}
    with output_folder(final) as tmp:
        crosswind_report(tmp / "report.html", results)
        (tmp / "results.json").write_text(dumps(results))
    return results
