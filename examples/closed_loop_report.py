"""A closed-loop simulation report from a recipe: `run_design` is what
`tsdesign design RECIPE --out DIR` calls.

    python examples/closed_loop_report.py [recipe] [out]

TSDESIGN_SMOKE=1 flies a tenth of each manoeuvre.
"""

import os
import sys

from tsdesign.design import run_design

SMOKE = os.environ.get("TSDESIGN_SMOKE") == "1"
recipe = sys.argv[1] if len(sys.argv) > 1 else "f16_gs_vs_pdc"  # fixed mu: no search
out = sys.argv[2] if len(sys.argv) > 2 else "reports/example"
run = run_design(recipe, out, t_final_scale=0.1 if SMOKE else 1.0)
print(run.design.summary())
for manoeuvre, laws in run.runs.items():
    for law, res in laws.items():
        print(manoeuvre, "/", law, "completed" if res.completed else res.message)
print("report:", run.paths["report"])
