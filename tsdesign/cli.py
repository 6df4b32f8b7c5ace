"""The ``tsdesign`` command.

    tsdesign validate a310 [--out DIR] [--scenario paper|glide|all]
    tsdesign trim AIRCRAFT [--airspeed M_S | --calibrated-airspeed M_S]
                  [--altitude M | --gear-height M] [--gamma-deg DEG]
    tsdesign polytope RECIPE [--out DIR]
    tsdesign analyze RECIPE [CONTROLLER] [--law NAME] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from .errors import ModelDefinitionError, TsdesignError

__all__ = ["main"]


def _cmd_validate(args: argparse.Namespace) -> int:
    from ._outputs import check_destination, output_folder
    from .aircraft import load_aircraft
    from .validation import GLIDE_SCENARIO, PAPER_SCENARIO, run_validation, write_validation_report

    check_destination(args.out)  # before the simulations
    aircraft = load_aircraft(args.aircraft)
    if aircraft.plant != "a310":
        raise ModelDefinitionError(f"the validation scenarios are the A310 fuzzy model's ([B24] Section 5); "
                                   f"{args.aircraft!r} is a {aircraft.plant!r} plant, not 'a310'")
    scenarios = {"paper": [PAPER_SCENARIO], "glide": [GLIDE_SCENARIO], "all": [PAPER_SCENARIO, GLIDE_SCENARIO]}
    results = []
    for sc in scenarios[args.scenario]:
        res = run_validation(aircraft, sc)
        print(res.vaf_table())
        for key, run in res.runs.items():
            for e in run.events:
                print(f"  event ({key}): {e.message}")
        print(f"  derivatives fuzzy vs nonlinear: max relative difference {res.derivative_max_rel_error:.3g}")
        print("  wall time: " + ", ".join(f"{k} {v:.3f} s" for k, v in res.wall_times_s.items()))
        print()
        results.append(res)
    with output_folder(args.out) as tmp:
        written = write_validation_report(results, tmp, aircraft)
    print(f"report: {Path(args.out) / Path(written).relative_to(tmp)}")
    return 0


def _cmd_trim(args: argparse.Namespace) -> int:
    from .aircraft import load_aircraft

    model = load_aircraft(args.aircraft).model()
    kw = {}
    if args.airspeed is not None:
        kw["airspeed_m_s"] = args.airspeed
    if args.calibrated_airspeed is not None:
        kw["calibrated_airspeed_m_s"] = args.calibrated_airspeed
    if args.altitude is not None:
        kw["altitude_m"] = args.altitude
    if args.gear_height is not None:
        kw["gear_height_m"] = args.gear_height
    if args.gamma_deg:
        kw["flight_path_angle_rad"] = math.radians(args.gamma_deg)
    _check_trim_options(model, args.aircraft, kw)
    tr = model.trim(**kw)
    width = max(len(k) for k in tr.as_dict())
    for k, v in tr.as_dict().items():
        angle = k.endswith("_rad") or k in ("alpha", "theta", "phi", "psi", "da", "de", "dr", "elevator")
        extra = f"   ({math.degrees(v):.4f} deg)" if angle else ""
        print(f"{k:>{width}} = {v:.10g}{extra}")
    return 0


_TRIM_OPTIONS = {"airspeed_m_s": "--airspeed", "calibrated_airspeed_m_s": "--calibrated-airspeed",
                 "altitude_m": "--altitude", "gear_height_m": "--gear-height",
                 "flight_path_angle_rad": "--gamma-deg"}


def _check_trim_options(model, aircraft: str, kw: dict) -> None:
    """Name the missing or foreign options of this aircraft's trim (from its signature)."""
    import inspect

    params = inspect.signature(model.trim).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    foreign = [_TRIM_OPTIONS[k] for k in kw if k not in params]
    if foreign:
        takes = [_TRIM_OPTIONS[k] for k in params if k in _TRIM_OPTIONS]
        raise ModelDefinitionError(f"{aircraft} trim: {', '.join(foreign)} does not apply "
                                   f"(it takes {', '.join(takes)})")
    missing = [_TRIM_OPTIONS.get(k, k) for k, p in params.items()
               if p.kind is inspect.Parameter.KEYWORD_ONLY and p.default is inspect.Parameter.empty and k not in kw]
    if missing:
        raise ModelDefinitionError(f"{aircraft} trim: {', '.join(missing)} is required (SI units: m/s, m)")


def _cmd_polytope(args: argparse.Namespace) -> int:
    from ._outputs import check_destination, output_folder
    from .design_outputs import write_polytope_outputs
    from .recipe import load_recipe
    from .stages import build_polytope

    recipe = load_recipe(args.recipe)
    out = check_destination(args.out or f"reports/{recipe.path.stem}/polytope")  # before the polytope
    step = build_polytope(recipe)
    print(f"{recipe.name}: {step.ts_model}")
    print(step.summary())
    with output_folder(out) as tmp:
        written = write_polytope_outputs(step, tmp)
    for kind, path in written.items():
        print(f"  {kind}: {out / Path(path).relative_to(tmp)}")
    return 0


def _cmd_design(args: argparse.Namespace, compare: bool = False) -> int:
    from .design import run_design
    from .recipe import load_recipe

    rec = load_recipe(args.recipe)
    out = Path(args.out) if args.out else Path("reports") / rec.path.stem / ("compare" if compare else "design")
    run = run_design(args.recipe, out, compare=compare, t_final_scale=args.time_scale,
                     workers=_workers(args.workers))
    d = run.design
    print(d.summary())
    for man, laws in run.runs.items():
        for law, res in laws.items():
            m = res.metrics()
            ch = "  ".join(f"{k}: IAE {v['IAE']:.3g} peak {v['peak_error']:.3g}" for k, v in m["channels"].items())
            status = res.status if res.status == "flown" else f"{res.status}: {res.message}"
            print(f"{man} / {law}: {ch}  saturated {m['saturated_fraction']:.1%}  [{status}]")
    print("stages (s): " + ", ".join(f"{k} {v:.1f}" for k, v in run.timings.items()))
    print(f"report: {run.paths['report']}")
    print(f"results: {run.paths['results']}; controller: {run.paths['controller']} (+ .json, controller.mat)")
    own = run.comparison.own_law
    departed = sorted({law for laws in run.runs.values() for law, r in laws.items() if law != own and
                       r.status != "flown"})
    if departed:
        print(f"baselines not flown on every manoeuvre (results of the comparison, not failures): {departed}")
    return _exit_code(run.runs, only=own)


def _cmd_landing(args: argparse.Namespace) -> int:
    from .autoland import run_landing
    from .budget import human_bytes
    from .landing.campaign import RUN_RECORD_BYTES, check_campaign
    from .recipe import load_recipe

    check_campaign(args.runs, args.batch_size, args.workers, args.scheduler)
    rec = load_recipe(args.recipe)
    out = Path(args.out) if args.out else Path("reports") / rec.path.stem / "landing"
    batches = -(-args.runs // args.batch_size)
    where = f"on the scheduler {args.scheduler}" if args.scheduler else (
        f"on {args.workers} worker processes" if args.workers > 1 else "in this process")
    from .landing.benchmark import check_limits

    limits = _name_values(args.limit, "--limit", "NAME=VALUE, e.g. crosswind_kt=20")
    check_limits(limits)
    from .autoland import landing_settings

    settings = landing_settings(rec, protocol=args.protocol, dispersions=args.dispersions)  # refusals before the cost
    if args.crosswind_max_kt is not None:
        from .autoland import with_crosswind_range

        settings = with_crosswind_range(settings, args.crosswind_max_kt)
    print(f"protocol: {settings.protocol}", flush=True)
    from .landing.campaign import core_seconds_per_landing

    print(f"campaign: {args.runs} landings in {batches} batch(es) of at most {args.batch_size}, {where}; their "
          f"records about {human_bytes(args.runs * RUN_RECORD_BYTES)}; {core_seconds_per_landing(settings)}, a run "
          "the batch cannot converge up to a minute (the progress bar gives the ETA)", flush=True)
    res = run_landing(args.recipe, out, runs=args.runs, seed=args.seed, workers=args.workers,
                      dispersions=args.dispersions, limits=limits or None, protocol=args.protocol,
                      crosswind_max_kt=args.crosswind_max_kt,
                      scheduler=args.scheduler, batch_size=args.batch_size)
    for r in res["nominal"]:
        print(f"{r['case']}: {r['status'][:120]}")
    for v in res["violations"]:
        est = "not evaluated" if v["probability"] is None else (
            f"{v['violations']}/{v['evaluated']} = {v['probability']:.3g}, 95 % CI "
            f"[{v['interval'][0]:.3g}, {v['interval'][1]:.3g}]")
        print(f"{v['requirement']}: {est}")
    print(f"report: {out / 'report.html'}; results: {out / 'results.json'}; runs: {out / 'runs.csv'}")
    return 0 if all(r["status"] == "touched down" for r in res["nominal"]) else EXIT_NOT_FLOWN


def _workers(value: int | None) -> int:
    """``--workers``: an integer >= 1 (default: the cores available, at most 4)."""
    from .parallel import default_workers

    if value is None:
        return default_workers()
    if value < 1:
        raise ModelDefinitionError(f"--workers must be an integer >= 1 (processes for the designs and flights), "
                                   f"got {value}")
    return value


EXIT_NOT_FLOWN = 3  # the law asked for did not end "flown" on a manoeuvre (left the envelope, not converged, ...)


def _exit_code(runs, only: str | None = None) -> int:
    """0 when every run of every manoeuvre was flown (converged), EXIT_NOT_FLOWN otherwise;
    ``only``: the law whose runs decide (a comparison's baselines that depart are its results)."""
    return 0 if all(r.status == "flown" for laws in runs.values() for name, r in laws.items()
                    if only is None or name == only) else EXIT_NOT_FLOWN


def _name_values(items: Sequence[str] | None, flag: str, form: str) -> dict[str, float]:
    """``NAME=NUMBER`` options (repeatable flags) as a dict; one clear line for anything else."""
    out: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or not name or number is None:
            raise ModelDefinitionError(f"{flag} {item!r}: must be {form}")
        out[name] = number
    return out


def _cmd_simulate(args: argparse.Namespace) -> int:
    """Fly a saved controller (controller.npz/.json + ts_model.npz/.json) on a recipe's manoeuvres:
    the metrics JSON on standard output, into ``--out FILE.json``, or with the report into the
    folder ``--out DIR``."""
    from ._json import dumps
    from ._outputs import check_destination, check_file_destination, output_folder
    from .design import fly_saved
    from .design_outputs import write_saved_flight

    out = None if args.out is None else Path(args.out)
    as_file = out is not None and out.suffix == ".json"
    if out is not None:  # before the flights
        (check_file_destination if as_file else check_destination)(out)
    gains = _name_values(args.input_gain, "--input-gain", "NAME=FACTOR, e.g. elevator=1.5")
    flight = fly_saved(args.recipe, args.controller, t_final_scale=args.time_scale, law=args.law,
                       input_gains=gains or None, input_delay_s=args.input_delay_s)
    runs = flight.runs
    metrics = {man: {k: v.metrics() for k, v in laws.items()} for man, laws in runs.items()}
    if out is None:
        print(dumps(metrics))
    elif as_file:
        tmp = out.parent / (out.name + ".part")
        tmp.write_text(dumps(metrics))
        tmp.replace(out)  # never a half-written file
        print(f"results: {out}")
    else:
        with output_folder(out) as tmp:
            write_saved_flight(tmp, flight, Path(args.controller))
        print(f"report: {out / 'report.html'}; results: {out / 'results.json'}")
    return _exit_code(runs)


def _cmd_analyze(args: argparse.Namespace) -> int:
    """The engineering verdict on a saved PDC law: margins at the actuators and the sensors, the
    delay margin, the frozen poles, noise to command (results.json key ``engineering``)."""
    from ._outputs import check_destination
    from .design import analyze_saved
    from .stages import unit_lookup

    out = Path(args.out) if args.out is not None else None
    if out is not None:
        check_destination(out)
    if _flies_the_baseline(args.recipe):
        return _analyze_baseline(args, out)
    if args.controller is None:
        raise ModelDefinitionError("tsdesign analyze: CONTROLLER (the folder of the saved law) is needed for a "
                                   "TS/LMI recipe; only a recipe that flies the benchmark's baseline "
                                   "(law = \"calc-baseline\") is analysed without one")
    a = analyze_saved(args.recipe, args.controller, law=args.law)
    results = {"recipe": a.recipe.name, "controller_folder": str(args.controller), "law": a.law,
               "engineering": a.engineering, "noise_to_command": a.noise, "wall_s": a.wall_time_s}
    worst = a.engineering["worst"]
    for b in ("all actuators", "all sensors"):
        if b in worst:
            v = worst[b]
            print(f"{b}: disk margin {v['disk_margin_db']:.3g} dB at {v['disk_margin_db_point']}, delay margin "
                  f"{v['delay_margin_s'] * 1000:.3g} ms at {v['delay_margin_s_point']}")
    return _write_analysis(out, results, title=f"{a.recipe.title}: engineering verdict", eng=a.engineering,
                           noise=a.noise, unit_of=unit_lookup(a.recipe.plant.build()), law=a.law)


def _write_analysis(out: Path | None, results: dict, **report) -> int:
    """``tsdesign analyze``'s outputs: the JSON on standard output, or ``out``/results.json and report.html."""
    from ._json import dumps
    from ._outputs import output_folder
    from .report.engineering import analysis_report

    if out is None:
        print(dumps(results))
        return 0
    with output_folder(out) as tmp:
        (tmp / "results.json").write_text(dumps(results))
        analysis_report(tmp / "report.html", **report)
    print(f"report: {out / 'report.html'}; results: {out / 'results.json'}")
    return 0


def _flies_the_baseline(recipe_path: str) -> bool:
    """Whether the recipe's ``[landing] law`` is the benchmark's baseline (read before any work)."""
    from .recipe import load_recipe

    recipe = load_recipe(recipe_path)
    return recipe.landing is not None and recipe.landing.law == "calc-baseline"


def _analyze_baseline(args: argparse.Namespace, out: Path | None) -> int:
    """``tsdesign analyze`` of the benchmark's baseline: its landing loop linearised along the approach."""
    from .autoland import analyze_baseline

    if args.controller is not None or args.law is not None:
        raise ModelDefinitionError(f"tsdesign analyze {args.recipe}: the benchmark's baseline has published gains and "
                                   "no saved controller: give the recipe alone (no CONTROLLER, no --law)")
    t0 = time.perf_counter()
    recipe, eng, noise = analyze_baseline(args.recipe)
    results = {"recipe": recipe.name, "controller_folder": None, "law": "calc-baseline", "engineering": eng,
               "noise_to_command": noise, "wall_s": time.perf_counter() - t0}
    v = eng["worst"]["all actuators"]
    print(f"all actuators: disk margin {v['disk_margin_db']:.3g} dB at {v['disk_margin_db_point']}, delay margin "
          f"{v['delay_margin_s'] * 1000:.3g} ms at {v['delay_margin_s_point']}")
    return _write_analysis(out, results, title=f"{recipe.title}: engineering verdict", eng=eng, noise=noise,
                           unit_of=None, law="the benchmark's baseline autoland (published gains), its landing loop "
                                             "linearised along the approach")


def _cmd_crosswind(args: argparse.Namespace) -> int:
    """The crosswind capability of an autoland recipe's law (the benchmark's score)."""
    from .autoland import landing_settings, run_crosswind
    from .landing.campaign import check_campaign, core_seconds_per_landing
    from .landing.crosswind import CROSSWIND_LEVELS_KT
    from .recipe import load_recipe

    levels = CROSSWIND_LEVELS_KT
    if args.levels is not None:
        try:
            levels = tuple(float(v) for v in args.levels.split(","))
        except ValueError:
            raise ModelDefinitionError(f"--levels {args.levels!r}: must be increasing numbers of knots separated "
                                       "by commas, e.g. 10,20,30") from None
        if not levels or sorted(levels) != list(levels) or any(not 0 < k <= 60 for k in levels):
            raise ModelDefinitionError(f"--levels {args.levels!r}: must be increasing numbers of knots in (0, 60]")
    check_campaign(args.runs, args.batch_size, args.workers, args.scheduler)
    rec = load_recipe(args.recipe)
    settings = landing_settings(rec, protocol=args.protocol)
    if settings.dispersions != "calc":
        raise ModelDefinitionError(f"{rec.path.name}: the crosswind capability is read on the 'calc' dispersions; "
                                   f"this recipe draws {settings.dispersions!r} (use --protocol calc or "
                                   "calc-true-states)")
    out = Path(args.out) if args.out else Path("reports") / rec.path.stem / "crosswind"
    print(f"cost: up to {len(levels)} levels x 2 campaigns x {args.runs} landings "
          f"({2 * len(levels) * args.runs} landings); {core_seconds_per_landing(settings)}", flush=True)
    res = run_crosswind(args.recipe, out, runs=args.runs, seed=args.seed, workers=args.workers,
                        scheduler=args.scheduler, batch_size=args.batch_size, protocol=args.protocol, levels=levels)
    for lv in res["levels"]:
        print(f"{lv['crosswind_kt']:g} kt: average {'met' if lv['average']['met'] else 'missed'}, "
              f"limit {'met' if lv['limit']['met'] else 'missed'}")
    cap = res["crosswind_capability_kt"]
    print(f"crosswind capability: {'none of the levels' if cap is None else f'{cap:g} kt'}; report: "
          f"{out / 'report.html'}")
    return 0


def _cmd_risk(args: argparse.Namespace) -> int:
    """Table 6 risks of an autoland recipe's law by subset simulation (and importance sampling),
    beside the Gaussian tail and the Clopper-Pearson interval of a direct campaign."""
    from ._json import dumps
    from ._outputs import check_destination, output_folder
    from .autoland import design_autoland
    from .landing.calc_risk import CALC_RISKS
    from .landing.rare import landing_risk, risk_event
    from .report.risk import risk_report

    events = args.event or [c.risk for c in CALC_RISKS if c.quantity is not None]
    risks = [risk_event(e) for e in events]
    if args.method not in ("subset", "importance", "both"):
        raise ModelDefinitionError(f"--method must be 'subset', 'importance' or 'both', got {args.method!r}")
    if not (0 < args.target_p < 0.5):
        raise ModelDefinitionError(f"--target-p must be a probability in (0, 0.5), got {args.target_p}")
    if args.runs_per_level < 100 or args.runs_per_level % 10:
        raise ModelDefinitionError(f"--runs-per-level must be a multiple of 10 and >= 100 (p0 = 0.1), got "
                                   f"{args.runs_per_level}")
    if args.workers < 1:
        raise ModelDefinitionError(f"--workers must be an integer >= 1, got {args.workers}")
    out = check_destination(Path(args.out)) if args.out is not None else None
    levels = max(1, math.ceil(math.log(args.target_p) / math.log(0.1)))
    print(f"cost: at most {len(risks)} x {levels + 1} levels x {args.runs_per_level} landings "
          f"(~{len(risks) * (levels + 1) * args.runs_per_level} landings)", file=sys.stderr)
    bundle, _ = design_autoland(args.recipe)
    lateral = bundle.channel == "runway"
    rows = []
    for r in risks:
        if r.quantity is None or (not lateral and r.lateral):
            rows.append({"risk": r.risk, "event": r.event,
                         "note": r.note if r.quantity is None else "not evaluated (longitudinal plant)"})
            continue
        rows.append(landing_risk(bundle, r, method=args.method, target_p=args.target_p,
                                 runs_per_level=args.runs_per_level, seed=args.seed, workers=args.workers))
        row = rows[-1]
        print(f"{r.risk}: subset {row['subset']['p']:.3g} (c.o.v. {row['subset']['cov']:.2g}), "
              f"{row['landings']} landings")
    results = {"recipe": str(args.recipe), "method": args.method, "target_p": args.target_p,
               "runs_per_level": args.runs_per_level, "seed": args.seed, "risks": rows}
    if out is None:
        print(dumps(results))
        return 0
    with output_folder(out) as tmp:
        (tmp / "results.json").write_text(dumps(results))
        risk_report(tmp / "report.html", results)
    print(f"report: {out / 'report.html'}; results: {out / 'results.json'}")
    return 0


def _cmd_worst_case(args: argparse.Namespace) -> int:
    """The dispersions that bring a landing requirement closest to its limit (a global search),
    the worst cases re-flown with their trajectories and kept as regression cases."""
    from ._json import dumps
    from ._outputs import check_destination, output_folder
    from .autoland import design_autoland
    from .landing.benchmark import REQUIREMENTS
    from .landing.flight import fly_landing
    from .landing.rare import DispersionSpace
    from .landing.worst_case import worst_landings
    from .recipe import load_recipe
    from .report.html import HtmlReport, figure_png
    from .report.landing import trajectory_figure

    req = next((r for r in REQUIREMENTS if args.requirement in (r.name, r.quantity)), None)
    if req is None:
        raise ModelDefinitionError(f"--requirement {args.requirement!r} is not one of "
                                   f"{[r.name for r in REQUIREMENTS]} (or their quantities "
                                   f"{[r.quantity for r in REQUIREMENTS]})")
    landing = load_recipe(args.recipe).landing
    minimum = 2 * 20 * (DispersionSpace() if landing is None else DispersionSpace.of(landing)).dim
    if args.budget < minimum:
        raise ModelDefinitionError(f"--budget must be an integer >= {minimum} (two generations of the search), "
                                   f"got {args.budget}")
    out = check_destination(Path(args.out)) if args.out is not None else None
    print(f"cost: about {args.budget} landings", file=sys.stderr)
    bundle, _ = design_autoland(args.recipe)
    if req.lateral and bundle.channel != "runway":
        raise ModelDefinitionError(f"--requirement {req.name!r} is lateral; the recipe flies the plane of symmetry")
    found = worst_landings(bundle, req.quantity, req.low, req.high, budget=args.budget, seed=args.seed)
    flights = [fly_landing(bundle, {k: v for k, v in c.items() if k != "margin"}, keep_trajectory=True)
               for c in found["cases"]]
    for c, f in zip(found["cases"], flights, strict=True):
        c["reflown_" + req.quantity] = f.get(req.quantity)
        c["reflown_status"] = f["status"]
    results = {"recipe": str(args.recipe), "requirement": req.name, "seed": args.seed, "budget": args.budget,
               "worst_case": found}
    print(f"{req.name}: worst margin {found['worst_margin']:.4g} ({req.unit}) after {found['evaluations']} landings")
    if out is None:
        print(dumps(results))
        return 0
    with output_folder(out) as tmp:
        (tmp / "results.json").write_text(dumps(results))
        (tmp / "worst_cases.json").write_text(dumps({"requirement": req.name, "cases": found["cases"]}, indent=1))
        rep = HtmlReport(f"Worst cases of {req.name}: {args.recipe}")
        rep.paragraph(f"Differential evolution over the dispersion box ({found['evaluations']} landings, seed "
                      f"{args.seed}; the turbulence and noise realisation held), minimising the margin to the allowed "
                      f"interval [{req.low:.4g}, {req.high:.4g}] {req.unit}; negative: the requirement is "
                      "violated. The best cases, re-flown by the single-run runtime with their trajectories, are "
                      "kept in worst_cases.json.", cls="note")
        keys = [k for k in found["cases"][0] if k not in ("run", "disturbance_seed")]
        rep.table(keys, [[f"{c[k]:.4g}" if isinstance(c[k], float) else c[k] for k in keys] for c in found["cases"]])
        traj = [(f"case {i}", f["trajectory"]) for i, f in enumerate(flights) if f.get("trajectory") is not None]
        if traj:
            rep.image(figure_png(trajectory_figure(traj)), "the worst cases re-flown")
        rep.write(tmp / "report.html")
    print(f"report: {out / 'report.html'}; results: {out / 'results.json'}; cases: {out / 'worst_cases.json'}")
    return 0


def _cmd_table(args: argparse.Namespace) -> int:
    """The Markdown comparison table of a results.json (the README's table)."""
    import json

    from .report.tables import comparison_table

    path = Path(args.results)
    if path.is_dir():
        path = path / "results.json"
    try:
        results = json.loads(path.read_text())
    except FileNotFoundError:
        raise ModelDefinitionError(f"{path}: no such results file (written by `tsdesign design/compare --out`)") \
            from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ModelDefinitionError(f"{path}: not a results.json ({exc})") from None
    except IsADirectoryError:
        raise ModelDefinitionError(f"{path}: is a folder without a results.json") from None
    mans = results.get("manoeuvres") if isinstance(results, dict) else None
    if not (isinstance(mans, dict) and mans and all(isinstance(v, dict) for v in mans.values())):
        raise ModelDefinitionError(f"{path}: no 'manoeuvres' table of laws in it (a results.json written by "
                                   "`tsdesign design/compare --out`)")
    try:
        table = comparison_table(results)
    except (KeyError, TypeError, AttributeError, ValueError, IndexError) as exc:
        raise ModelDefinitionError(f"{path}: a results.json with missing or malformed entries "
                                   f"({type(exc).__name__}: {exc}); re-create it with `tsdesign compare --out`") \
            from None
    print(table)
    return 0


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = argparse.ArgumentParser(prog="tsdesign", description="TS fuzzy modelling and LMI flight-control design",
                                epilog="exit codes: 0 done (the recipe's law flown on every manoeuvre; a comparison's "
                                       "baselines that depart are results), 2 bad input, "
                                       f"{EXIT_NOT_FLOWN} the recipe's law (or the simulated law) was not flown on a "
                                       "manoeuvre, or a nominal landing did not touch down (see its verdict)")
    p.add_argument("--version", action="version", version=f"tsdesign {__version__}", help="print the version")
    sub = p.add_subparsers(dest="command", required=True)

    v = sub.add_parser("validate", help="fuzzy vs nonlinear validation report ([B24] Section 5)")
    v.add_argument("aircraft", help="aircraft name (models/<name>.toml) or path")
    v.add_argument("--out", default="reports/validation", help="output folder (default: reports/validation)")
    v.add_argument("--scenario", choices=("paper", "glide", "all"), default="all",
                   help="the paper's Figure 12 pulses, the toolbox's glide demonstration, or both (default)")
    v.set_defaults(func=_cmd_validate)

    t = sub.add_parser("trim", help="print a trim point")
    t.add_argument("aircraft", help="aircraft name (models/<name>.toml) or path")
    t.add_argument("--airspeed", type=float, help="true airspeed, m/s")
    t.add_argument("--calibrated-airspeed", type=float, help="calibrated airspeed, m/s")
    t.add_argument("--altitude", type=float, help="altitude, m")
    t.add_argument("--gear-height", type=float, help="main-gear height above the runway, m (A310)")
    t.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle, deg")
    t.set_defaults(func=_cmd_trim)

    po = sub.add_parser("polytope", help="build a recipe's TS polytope and report it")
    po.add_argument("recipe", help="recipe name (synthesis/<name>.toml) or path")
    po.add_argument("--out", help="output folder (default: reports/<recipe>/polytope)")
    po.set_defaults(func=_cmd_polytope)
    de = sub.add_parser("design", help="plant -> polytope -> LMI -> closed loop -> report, from a recipe")
    de.add_argument("recipe", help="recipe name (synthesis/<name>.toml) or path")
    de.add_argument("--out", help="output folder (default: reports/<recipe>/design)")
    de.add_argument("--time-scale", type=float, default=1.0, help="scale the manoeuvre durations (smoke runs)")
    de.add_argument("--workers", type=int, help="processes for the flights (default: the cores, at most 4)")
    de.set_defaults(func=_cmd_design)
    co = sub.add_parser("compare", help="design plus the recipe's baselines (gain scheduling, vertex blend, ...)")
    co.add_argument("recipe", help="recipe name (synthesis/<name>.toml) or path, with a [baselines] section")
    co.add_argument("--out", help="output folder (default: reports/<recipe>/compare)")
    co.add_argument("--time-scale", type=float, default=1.0, help="scale the manoeuvre durations (smoke runs)")
    co.add_argument("--workers", type=int, help="processes for the designs and flights (default: the cores, at most 4)")
    co.set_defaults(func=lambda a: _cmd_design(a, compare=True))
    si = sub.add_parser("simulate", help="fly a saved controller folder on a recipe's manoeuvres")
    si.add_argument("recipe", help="the recipe the controller was designed from (its manoeuvres are flown)")
    si.add_argument("controller", help="folder with controller.npz/.json and ts_model.npz/.json")
    si.add_argument("--time-scale", type=float, default=1.0, help="scale the manoeuvre durations (smoke runs)")
    si.add_argument("--law", help="one of a comparison's other TS laws (controllers/<law>.npz), by name")
    si.add_argument("--out", help="FILE.json: the metrics JSON there instead of standard output; DIR: a folder with "
                                  "report.html and results.json")
    si.add_argument("--input-gain", action="append", metavar="NAME=FACTOR",
                    help="scale the law's feedback on input NAME by FACTOR (repeatable): fly a gain margin")
    si.add_argument("--input-delay-s", type=float, metavar="T",
                    help="delay every command by T seconds (a Padé approximant of order 6): fly a delay margin")
    si.set_defaults(func=_cmd_simulate)
    an = sub.add_parser("analyze", help="margins (actuators, sensors, delay), frozen poles and noise to command of a "
                                        "saved law")
    an.add_argument("recipe", help="the recipe the controller was designed from")
    an.add_argument("controller", nargs="?", help="folder with controller.npz/.json and ts_model.npz/.json (not "
                                                  "for a recipe that flies the benchmark's baseline)")
    an.add_argument("--law", help="one of a comparison's other PDC laws (controllers/<law>.npz), by name")
    an.add_argument("--out", help="output folder: report.html and results.json (default: the JSON on standard "
                                  "output)")
    an.set_defaults(func=_cmd_analyze)
    from .landing.campaign import DEFAULT_BATCH_SIZE

    la = sub.add_parser("landing", help="design an autoland recipe and fly a Monte Carlo landing campaign")
    la.add_argument("recipe", help="an autoland recipe (synthesis/a310_autoland.toml)")
    la.add_argument("--runs", type=int, default=100, help="landings in the campaign (default 100)")
    la.add_argument("--seed", type=int, default=0, help="campaign seed: run i draws from the stream (seed, i)")
    la.add_argument("--out", help="output folder (default: reports/<recipe>/landing)")
    la.add_argument("--workers", type=int, default=1, help="Dask worker processes (default 1: no Dask)")
    la.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)")
    la.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE,
                    help="landings flown as one (runs, states) batch, one Dask task each "
                         f"(default {DEFAULT_BATCH_SIZE})")
    la.add_argument("--dispersions", choices=("campaign", "calc"),
                    help="the runs' dispersions: 'campaign' (Table 5's laws unclipped, on the beam) or 'calc' (Table 5 "
                         "with its clipping, runway altitude, approach-speed rule, 30 m below the beam); default: "
                         "the recipe's landing.dispersions")
    la.add_argument("--protocol", choices=("tsdesign", "calc", "calc-true-states"),
                    help="the evaluation protocol: 'calc' the benchmark's (its dispersions, start offsets, wind "
                         "build-up, turbulence, ILS noise and its measured-output rule, which refuses a law reading "
                         "an unmeasured signal), 'calc-true-states' the same without the rule (softer: labelled), "
                         "'tsdesign' the recipe's [landing] as written; default: the recipe's landing.protocol")
    la.add_argument("--crosswind-max-kt", type=float, metavar="K",
                    help="clip the 'calc' draws' crosswind to +-K kt instead of Table 5's 20 (the average risk at "
                         "that crosswind level, the benchmark's step 1)")
    la.add_argument("--limit", action="append", metavar="NAME=VALUE",
                    help="fix a parameter in every run (a limit-risk campaign, read against Table 6's limit "
                         "thresholds): crosswind_kt, headwind_kt, mass_t, xcg_percent_mac, runway_altitude_ft, "
                         "isa_deviation_degC, runway_slope_percent, glide_slope_deg (repeatable)")
    la.set_defaults(func=_cmd_landing)
    cw = sub.add_parser("crosswind", help="the crosswind capability of an autoland: the largest crosswind at which "
                                          "the average and the limit risks both meet Table 6")
    cw.add_argument("recipe", help="an autoland recipe flown on the 'calc' dispersions "
                                   "(synthesis/a310_calc_baseline.toml)")
    cw.add_argument("--runs", type=int, default=200, help="landings per campaign (two campaigns per level; "
                                                          "default 200)")
    cw.add_argument("--seed", type=int, default=0, help="campaign seed")
    cw.add_argument("--workers", type=int, default=1, help="Dask worker processes (default 1: no Dask)")
    cw.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)")
    cw.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE, help="landings per batch")
    cw.add_argument("--protocol", choices=("tsdesign", "calc", "calc-true-states"),
                    help="the evaluation protocol (default: the recipe's landing.protocol)")
    cw.add_argument("--levels", help="the crosswind levels searched, kt, increasing, comma-separated "
                                     "(default 10,15,20,25,30,35)")
    cw.add_argument("--out", help="output folder (default: reports/<recipe>/crosswind)")
    cw.set_defaults(func=_cmd_crosswind)
    ri = sub.add_parser("risk", help="Table 6 risks of an autoland by subset simulation and importance sampling")
    ri.add_argument("recipe", help="an autoland recipe (synthesis/a310_autoland.toml)")
    ri.add_argument("--event", action="append", help="a Table 6 risk by name, e.g. 'hard landing (average)' "
                                                     "(repeatable; default: every one tsdesign evaluates)")
    ri.add_argument("--method", default="subset", help="subset, importance (after a subset run, at its design "
                                                      "point) or both (default subset)")
    ri.add_argument("--target-p", type=float, default=1e-6, help="the smallest probability sought (sets the "
                                                                 "number of levels; default 1e-6)")
    ri.add_argument("--runs-per-level", type=int, default=1000, help="landings per level (default 1000)")
    ri.add_argument("--seed", type=int, default=0, help="the estimators' seed")
    ri.add_argument("--workers", type=int, default=1, help="processes flying each batch (default 1)")
    ri.add_argument("--out", help="output folder: report.html and results.json (default: the JSON on standard "
                                  "output)")
    ri.set_defaults(func=_cmd_risk)
    wc = sub.add_parser("worst-case", help="search the dispersions for the landings nearest a requirement's limit")
    wc.add_argument("recipe", help="an autoland recipe (synthesis/a310_autoland.toml)")
    wc.add_argument("--requirement", required=True, help="a requirement by name or quantity, e.g. sink_rate_m_s")
    wc.add_argument("--budget", type=int, default=2000, help="landings the search may fly (default 2000)")
    wc.add_argument("--seed", type=int, default=0, help="the search's seed")
    wc.add_argument("--out", help="output folder: report.html, results.json, worst_cases.json (default: the JSON "
                                  "on standard output)")
    wc.set_defaults(func=_cmd_worst_case)
    ta = sub.add_parser("table", help="print the Markdown comparison table of a results.json")
    ta.add_argument("results", help="results.json, or the folder `tsdesign compare --out` wrote")
    ta.set_defaults(func=_cmd_table)
    return p


def cli_reference() -> str:
    """The command reference (docs/cli.md) written from the parsers themselves: every
    subcommand's usage, what it does and each argument with its help and default."""
    p = _parser()
    subs = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    for parser in (p, *subs.choices.values()):  # the page's width, not the terminal's (the page is the same anywhere)
        parser.formatter_class = lambda prog: argparse.HelpFormatter(prog, width=100)
    out = ["<!-- generated by `make docs` from tsdesign.cli's parsers: edit the parsers, not this page -->\n",
           "# The `tsdesign` command\n\n", f"{p.description}.\n\n", "```\n", p.format_usage(), "```\n\n",
           f"Exit codes: {p.epilog.removeprefix('exit codes: ')}.\n"]
    helps = {a.dest: a.help for a in subs._choices_actions}
    for name, sub in subs.choices.items():
        out += [f"\n## `tsdesign {name}`\n\n", f"{helps.get(name, '')}.\n\n", "```\n",
                sub.format_usage().replace("usage: ", ""), "```\n\n",
                "| argument | meaning | default |\n|---|---|---|\n"]
        for a in sub._actions:
            if a.dest == "help":
                continue
            flag = ", ".join(a.option_strings) if a.option_strings else a.dest
            metavar = "" if a.option_strings == [] or a.nargs == 0 else f" {(a.metavar or a.dest).upper()}"
            choices = f" (one of {', '.join(map(str, a.choices))})" if a.choices else ""
            default = "–" if a.default in (None, argparse.SUPPRESS) or not a.option_strings else f"`{a.default}`"
            text = (a.help or "").replace("|", "\\|")
            out.append(f"| `{flag}{metavar}` | {text}{choices} | {default} |\n")
    return "".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except TsdesignError as exc:  # the project's own errors only: anything else is a bug and shows its traceback
        print(f"tsdesign {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
