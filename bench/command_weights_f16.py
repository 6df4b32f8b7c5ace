"""What a high-pass weight on the elevator command costs and buys on the F-16 (docs/frequency_weights.md).

The demo recipe (synthesis/f16_mrc_hinf.toml) with the condition ``quadratic`` (the weights are
written for the dual conditions), designed without a command weight and with
``command_weights = { elevator = { gain = k, corner_rad_s = 4π } }`` (2 Hz) for k = 1, 10, 100.
For each law: γ, the largest frozen |T_r→elevator(jω)| over the verdict's frozen points at
2 Hz and 10 Hz (the reference's channels, rad per unit of reference), the engineering verdict's
all-actuator disk and delay margins (the elevator lag added, as for every verdict), and the
recipe's two manoeuvres on the nonlinear F-16 (converged integrations; peak tracking errors).

Writes bench/results/command_weights_f16.json.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np
from records import emit, load_now

from tsdesign.lmi.analysis import frozen_closed_loop
from tsdesign.parallel import default_workers
from tsdesign.recipe import load_recipe
from tsdesign.sim.laws import PDCLaw
from tsdesign.stages import (
    build_polytope,
    engineering_verdict,
    fly_recipe,
    frozen_points,
    initial_trim,
    law_offsets,
    synthesize_recipe,
)

GAINS = (None, 1.0, 10.0, 100.0)
CORNER_RAD_S = 4.0 * math.pi  # 2 Hz


def _command_gain(d, aug, points, omega: float, k_input: int) -> float:
    """max over the frozen points of max_j |T_{r_j -> u_k}(jω)| (the reference columns of w_a)."""
    worst = 0.0
    for beta in points.values():
        A, B, _, _ = frozen_closed_loop(d, aug, beta)
        K, N = d.gains(beta)
        nr = aug.Er.shape[0]
        G = K @ np.linalg.solve(1j * omega * np.eye(A.shape[0]) - A, B[:, :nr]) + (N @ aug.Er)[:, :nr]
        worst = max(worst, float(np.max(np.abs(G[k_input]))))
    return worst


def main() -> None:
    load0 = load_now()
    base = load_recipe("f16_mrc_hinf").path.read_text().replace('condition = "T1-Q"', 'condition = "quadratic"', 1)
    out: dict = {"corner_rad_s": CORNER_RAD_S, "condition": "quadratic", "laws": {}}
    laws, designs = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in GAINS:
            name = "no weight" if k is None else f"elevator weight k = {k:g}"
            text = base if k is None else base.replace(
                "effort_weight = 10.0\n", "effort_weight = 10.0\ncommand_weights = { elevator = { gain = "
                f"{k!r}, corner_rad_s = {CORNER_RAD_S!r} }} }}\n", 1)
            path = Path(tmp) / f"f16_{len(designs)}.toml"
            path.write_text(text)
            rec = load_recipe(path)
            step = build_polytope(rec, progress=False)
            t0 = time.perf_counter()
            ref, aug, d = synthesize_recipe(rec, step, progress=False)
            wall = time.perf_counter() - t0
            points = frozen_points(step.ts_model, step.plant, rec)
            ke = list(step.ts_model.input_names).index("elevator")
            eng, _ = engineering_verdict(d, aug, step.ts_model, step.plant, rec)
            w = eng["worst"]
            out["laws"][name] = {
                "gamma": d.gamma, "status": d.status.value, "design_s": round(wall, 1),
                "elevator_per_reference_2Hz": _command_gain(d, aug, points, CORNER_RAD_S, ke),
                "elevator_per_reference_10Hz": _command_gain(d, aug, points, 5 * CORNER_RAD_S, ke),
                "all_actuators_disk_margin_db": w["all actuators"]["disk_margin_db"],
                "all_actuators_delay_margin_s": w["all actuators"]["delay_margin_s"],
                "elevator_disk_margin_db": w["actuator:elevator"]["disk_margin_db"],
                "all_sensors_disk_margin_db": w["all sensors"]["disk_margin_db"]}
            designs[name] = (d, rec, step, ref)
    d0, rec0, step0, ref0 = designs["no weight"]
    trim = initial_trim(step0.plant, rec0.require("simulation"))
    offset = law_offsets(rec0.controller.offsets, step0, step0.plant, trim)
    laws = {name: PDCLaw(d, step0.ts_model, offset=offset, name=name) for name, (d, *_r) in designs.items()}
    runs = fly_recipe(rec0, step0, ref0, laws, trim=trim, progress=False, workers=default_workers())
    def flight(r) -> dict:
        return {"status": r.status, "converged": r.integration["converged"],
                "peak_error": {c: round(v["peak_error"], 3) for c, v in r.metrics()["channels"].items()}}

    out["flights"] = {man: {law: flight(r) for law, r in per.items()} for man, per in runs.items()}
    emit("command_weights_f16", out, load_before=load0)


if __name__ == "__main__":
    main()
