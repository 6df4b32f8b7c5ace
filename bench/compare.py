"""Wall time of `tsdesign compare synthesis/f16_gs_vs_pdc.toml` (issue target: <= 5 min on 2 cores).

Prints JSON: the machine load before and after (os.getloadavg, the machine is
shared), the stage times, and per law and manoeuvre the verdict, the
integration method and its check, and the run time share.  ``--out DIR``
keeps the report folder (default: a temporary one).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time

from tsdesign._parallel import default_workers
from tsdesign.design import run_design


def main() -> None:
    out = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        run = run_design("f16_gs_vs_pdc", out or tmp, compare=True, progress=False, workers=default_workers())
    wall = time.perf_counter() - t0
    laws = {man: {law: {"status": r.status, "method": r.integration["method"].split(",")[0],
                        "converged": r.integration["converged"],
                        "peak_error": {k: round(v["peak_error"], 3) for k, v in r.metrics()["channels"].items()}}
                  for law, r in per.items()} for man, per in run.runs.items()}
    print(json.dumps({"target_wall_s": 300.0, "wall_s": round(wall, 1), "load_before": load0,
                      "load_after": os.getloadavg(), "cpu_count": os.cpu_count(), "workers": default_workers(),
                      "stages_s": {k: round(v, 1) for k, v in run.timings.items()}, "runs": laws}, indent=1))


if __name__ == "__main__":
    main()
