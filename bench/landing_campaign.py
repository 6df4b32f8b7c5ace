"""A landing campaign's outcome, as a record: ``tsdesign landing RECIPE --runs N --seed S``.

Usage: ``python bench/landing_campaign.py RECIPE [--runs N] [--seed S] [--workers W]
[--batch-size B] [--dispersions campaign|calc] [--protocol tsdesign|calc|calc-true-states]
[--limit NAME=VALUE ...]`` (defaults: 1000 runs, seed 0, 2 workers, the command's batch size, the
recipe's dispersions and protocol, no limit).
Runs the command (its report folder is temporary), then prints and writes the record
bench/results/landing_campaign_<recipe>_runs<N>_seed<S>.json (docs/results/landings.md): the
command's wall and stage times, the design's γ, each requirement's violations with the 95 %
Clopper–Pearson interval the command computed, the runs' outcomes and how each was
integrated, the range of every touchdown quantity over the runs within every requirement, the
nominal cases, and the gain-scheduled baseline's violations.

The figures are the command's own ``results.json``, summarised; nothing is recomputed.
Every number is a count over this seed's runs: the campaign's test, the benchmark's
1e-6 risk read from Gaussian tails, is not this (docs/a310_benchmark.md).
"""

from __future__ import annotations

import collections
import sys
import tempfile
from pathlib import Path

from records import emit, load_now, run_tsdesign

_VALUED = {"--runs": 1000, "--seed": 0, "--workers": 2, "--batch-size": None}
_DISPERSIONS = ("campaign", "calc")
_PROTOCOLS = ("tsdesign", "calc", "calc-true-states")


def _args(argv: list[str]) -> tuple[str, dict[str, int | None]]:
    """(recipe, options); one line on stderr and exit status 2 for anything else (before any work)."""
    if not argv or argv[0].startswith("-"):
        sys.stderr.write("landing_campaign.py: the first argument is a recipe (e.g. a310_autoland)\n")
        sys.exit(2)
    opts = dict(_VALUED)
    opts["--dispersions"] = None
    opts["--protocol"] = None
    opts["--limit"] = []
    k = 1
    while k < len(argv):
        a = argv[k]
        v = argv[k + 1] if k + 1 < len(argv) else None
        if a == "--protocol" and v in _PROTOCOLS:
            opts[a] = v
            k += 2
            continue
        if a == "--dispersions" and v in _DISPERSIONS:
            opts[a] = v
            k += 2
            continue
        if a == "--limit" and v is not None and "=" in v:
            opts[a].append(v)
            k += 2
            continue
        if a not in _VALUED or v is None or not v.isdigit() or (a != "--seed" and int(v) < 1):
            sys.stderr.write(f"landing_campaign.py: {a} {v!r} is not allowed; options: "
                             f"{', '.join(_VALUED)} with a non-negative integer (runs, workers, batch >= 1)\n")
            sys.exit(2)
        opts[a] = int(v)
        k += 2
    return argv[0], opts


def _summary(res: dict) -> dict:
    """The record's figures from a landing command's results.json."""
    runs = res["campaign"]
    reqs = res["requirements"]
    def ok(r: dict) -> bool:
        # None: a requirement this plant does not evaluate (the lateral ones of the longitudinal channel)
        return r["status"] == "touched down" and all(v is not False for v in r.get("verdicts", {}).values())

    good = [r for r in runs if ok(r)]
    ranges = {}
    for q in reqs:
        vals = [r[q["quantity"]] for r in good if r.get(q["quantity"]) is not None]
        if vals:
            ranges[q["quantity"]] = {"min": min(vals), "mean": sum(vals) / len(vals), "max": max(vals)}
    failed = [{"run": r["run"], "status": r["status"], **{q["quantity"]: r.get(q["quantity"]) for q in reqs},
               "violated": [k for k, v in r.get("verdicts", {}).items() if v is False]}
              for r in runs if not ok(r)]
    base = res.get("baseline") or {}
    nominal = [{k: r.get(k) for k in ("headwind_m_s", "crosswind_m_s", "status", "integration",
                                       *(q["quantity"] for q in reqs))} for r in res.get("nominal", [])]
    return {
        "recipe": res["recipe"], "runs": res["runs"], "seed": res["seed"], "workers": res.get("workers"),
        "gamma": res["design"].get("gamma"), "condition": res["design"].get("condition"),
        "premises": res["approach"].get("premises"), "wind_profile": res["approach"].get("wind_profile"),
        "turbulence": res["approach"].get("turbulence"), "ils_noise_ua": res["approach"].get("ils_noise_ua"),
        "dispersions": res["approach"].get("dispersions", "campaign"),
        "protocol": res["approach"].get("protocol", "tsdesign"), "law": res["approach"].get("law", "ts-lmi"),
        "softer_than_benchmark": (res.get("protocol") or {}).get("softer_than_benchmark"),
        "limits": [list(x) for x in res["approach"].get("limits", [])],
        "timings_s": {k: round(v, 1) for k, v in res["timings_s"].items()},
        "violations": [{k: v[k] for k in ("requirement", "evaluated", "violations", "probability", "interval")}
                       for v in res["violations"]],
        "within_every_requirement": len(good),
        "calc_risks": res.get("calc_risks"),
        "outcomes": dict(collections.Counter(r["status"].split(":")[0] for r in runs)),
        "converged": sum(bool(r.get("converged")) for r in runs),
        "integration": dict(collections.Counter(str(r.get("integration", "")).split(",")[0] for r in runs)),
        "ranges_within_every_requirement": ranges,
        "outside_ts_box": {"any": sum((r.get("outside_fraction") or 0) > 0 for r in runs),
                           "over_half": sum((r.get("outside_fraction") or 0) > 0.5 for r in runs)},
        "failed_runs": failed[:20],
        "nominal": nominal,
        "baseline": None if not base else {
            "name": base.get("name"), "runs": base.get("runs"),
            "violations": [{k: v[k] for k in ("requirement", "evaluated", "violations", "interval")}
                           for v in base.get("violations", [])]},
    }


def main() -> None:
    recipe, opts = _args(sys.argv[1:])
    load0 = load_now()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "campaign"
        cmd = [sys.executable, "-m", "tsdesign.cli", "landing", recipe, "--runs", str(opts["--runs"]),
               "--seed", str(opts["--seed"]), "--workers", str(opts["--workers"])]
        if opts["--batch-size"]:
            cmd += ["--batch-size", str(opts["--batch-size"])]
        if opts["--dispersions"]:
            cmd += ["--dispersions", opts["--dispersions"]]
        if opts["--protocol"]:
            cmd += ["--protocol", opts["--protocol"]]
        for item in opts["--limit"]:
            cmd += ["--limit", item]
        cmd += ["--out", str(out)]  # last: the record's command leaves it out
        done, wall, res = run_tsdesign(cmd, out / "results.json")
    figures = {"command": " ".join(["tsdesign", *cmd[3:-2]]), "exit_status": done.returncode,
               "wall_s": round(wall, 1), **_summary(res)}
    name = f"landing_campaign_{Path(recipe).stem}_runs{opts['--runs']}_seed{opts['--seed']}"
    if opts["--dispersions"]:
        name += f"_{opts['--dispersions']}"
    if opts["--protocol"]:
        name += f"_protocol_{opts['--protocol'].replace('-', '_')}"
    for item in opts["--limit"]:
        name += "_" + item.replace("=", "").replace(".", "p").replace("-", "m")
    emit(name, figures, load_before=load0)


if __name__ == "__main__":
    main()
