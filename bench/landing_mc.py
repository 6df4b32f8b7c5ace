"""Wall time of a landing campaign (issue target: 1000 landings on 2 cores in <= 60 s).

Designs synthesis/a310_autoland.toml, then flies the same N landings (default
16; ``--runs N``) serially and on a Dask LocalCluster of 2 workers, and prints
JSON: both wall times, their ratio, the per-landing time, the outcomes, and
the machine load before and after.  (The landings are not vectorised over
runs yet: the speed-up comes from the workers only.)
"""

from __future__ import annotations

import json
import os
import sys
import time

from tsdesign.autoland import design_autoland
from tsdesign.landing.campaign import run_campaign


def main() -> None:
    runs = int(sys.argv[sys.argv.index("--runs") + 1]) if "--runs" in sys.argv else 16
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    bundle, _ = design_autoland("a310_autoland", progress=False)
    design_s = time.perf_counter() - t0
    serial = run_campaign(bundle, runs, seed=0, batch_size=4, progress=False)
    dask = run_campaign(bundle, runs, seed=0, workers=2, batch_size=4, progress=False)
    outcomes: dict[str, int] = {}
    for r in dask["runs"]:
        key = r["status"].split(":")[0]
        outcomes[key] = outcomes.get(key, 0) + 1
    print(json.dumps({"target": "1000 landings <= 60 s on 2 cores", "runs": runs, "design_s": round(design_s, 1),
                      "serial_s": round(serial["wall_s"], 1), "dask_2_workers_s": round(dask["wall_s"], 1),
                      "speed_up": round(serial["wall_s"] / dask["wall_s"], 2),
                      "per_landing_s": round(serial["wall_s"] / runs, 2),
                      "projected_1000_s_on_2_workers": round(1000 * dask["wall_s"] / runs, 0),
                      "outcomes": outcomes, "load_before": load0, "load_after": os.getloadavg()}, indent=1))


if __name__ == "__main__":
    main()
