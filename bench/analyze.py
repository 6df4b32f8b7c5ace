"""The engineering verdict of a shipped design, as a record: ``tsdesign analyze RECIPE FOLDER``.

Usage: ``python bench/analyze.py RECIPE`` (e.g. f16_mrc_hinf, a310_autoland, a310_calc_baseline).  Designs the
recipe's law into a temporary folder (``tsdesign design --time-scale 0.02`` for a manoeuvre
recipe, ``tsdesign landing --runs 1`` for an autoland recipe: only the saved controller is
used), runs ``tsdesign analyze`` on it (a recipe that flies the benchmark's baseline has no controller:
``tsdesign analyze RECIPE``), then prints and writes bench/results/analyze_<recipe>.json
(docs/results/engineering.md): the worst margin of every break over the frozen points with the
point, the frozen poles, the noise-to-command table, and where the verdict has them the sensor set, the
RMS commands of the sensors' noise through the loop and a sampled law's certified delay.  The figures are the command's
``results.json``; nothing is recomputed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from records import emit, load_now, run_tsdesign


def main() -> None:
    if len(sys.argv) != 2 or sys.argv[1].startswith("-"):
        sys.stderr.write("analyze.py: one argument, a recipe (e.g. f16_mrc_hinf or a310_autoland)\n")
        sys.exit(2)
    recipe = sys.argv[1]
    load0 = load_now()
    env = {**os.environ, "MPLBACKEND": "Agg"}
    with tempfile.TemporaryDirectory() as tmp:
        law = Path(tmp) / "law"
        text = Path("synthesis", f"{Path(recipe).stem}.toml").read_text() if not recipe.endswith(".toml") else ""
        landing = "[landing]" in text
        baseline = 'law = "calc-baseline"' in text
        base = [sys.executable, "-m", "tsdesign.cli"]
        out = Path(tmp) / "analysis"
        if not baseline:
            make = (base + ["landing", recipe, "--runs", "1", "--out", str(law)] if landing
                    else base + ["design", recipe, "--time-scale", "0.02", "--out", str(law)])
            done = subprocess.run(make, capture_output=True, text=True, env=env)
            if not (law / "controller.npz").exists():
                sys.stderr.write(done.stderr[-2000:])
                sys.exit(done.returncode or 1)
        cmd = base + ["analyze", recipe, *([] if baseline else [str(law)]), "--out", str(out)]
        _, wall, res = run_tsdesign(cmd, out / "results.json")
    eng = res["engineering"]
    figures = {"command": f"tsdesign analyze {recipe}" + ("" if baseline else " FOLDER"), "law": res["law"],
               "wall_s": round(wall, 1), "scope": eng.get("scope"), "sensor_breaks": eng.get("sensor_breaks"),
               "points": eng["points"], "worst": eng["worst"], "poles": eng["poles"],
               "actuator_lags_s": eng.get("actuator_lags_s"), "noise_to_command": res["noise_to_command"],
               **{k: eng[k] for k in ("sensor_set", "noise_rms", "certified_delay", "sample_time_s") if eng.get(k)}}
    emit(f"analyze_{Path(recipe).stem}", figures, load_before=load0)


if __name__ == "__main__":
    main()
