"""The crosswind capability of an autoland, as a record: ``tsdesign crosswind RECIPE --runs N``.

Usage: ``python bench/crosswind.py RECIPE [--runs N] [--levels K1,K2,...] [--workers W]``
(defaults: 1000 runs per campaign, the command's levels, 2 workers).  Runs the command (its report
folder is temporary), then prints and writes bench/results/crosswind_<recipe>_runs<N>.json
(docs/results/landings.md): the capability, and per level searched the two campaigns' verdicts,
the Table 6 events missed and each risk's Gaussian reading.  Nothing is recomputed.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from records import emit, load_now, run_tsdesign


def _args(argv: list[str]) -> tuple[str, dict[str, str]]:
    if not argv or argv[0].startswith("-"):
        sys.exit("crosswind.py: the first argument is a recipe (e.g. a310_calc_baseline)")
    opts = {"--runs": "1000", "--workers": "2", "--levels": None}
    k = 1
    while k < len(argv):
        a, v = argv[k], argv[k + 1] if k + 1 < len(argv) else None
        if a not in opts or v is None or (a != "--levels" and not v.isdigit()):
            sys.exit(f"crosswind.py: {a} {v!r} is not allowed; options: --runs N, --workers W, --levels K1,K2,...")
        opts[a] = v
        k += 2
    return argv[0], opts


def main() -> None:
    recipe, opts = _args(sys.argv[1:])
    load0 = load_now()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "crosswind"
        cmd = [sys.executable, "-m", "tsdesign.cli", "crosswind", recipe, "--runs", opts["--runs"],
               "--workers", opts["--workers"]]
        if opts["--levels"]:
            cmd += ["--levels", opts["--levels"]]
        cmd += ["--out", str(out)]  # last: the record's command leaves it out
        done, wall, res = run_tsdesign(cmd, out / "results.json")
    levels = [{"crosswind_kt": lv["crosswind_kt"],
               **{step: {"met": lv[step]["met"], "missed": lv[step]["missed"], "runs": lv[step]["runs"],
                         "touched_down": lv[step]["touched_down"],
                         "risks": [{k: r[k] for k in ("risk", "event", "mean", "std", "p_gaussian", "violations",
                                                       "margin_decades")} for r in lv[step]["calc_risks"]]}
                  for step in ("average", "limit")}} for lv in res["levels"]]
    figures = {"command": " ".join(["tsdesign", *cmd[3:-2]]), "exit_status": done.returncode, "wall_s": round(wall, 1),
               "recipe": res["recipe"], "law": res["law"], "protocol": res["protocol"],
               "crosswind_capability_kt": res["crosswind_capability_kt"], "runs_per_campaign": res["runs_per_campaign"],
               "levels": levels}
    emit(f"crosswind_{Path(recipe).stem}_runs{opts['--runs']}", figures, load_before=load0)


if __name__ == "__main__":
    main()
