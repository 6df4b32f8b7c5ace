"""What covering the F-16's weight and c.g. ranges costs and buys (docs/coverage.md).

The demo recipe (synthesis/f16_mrc_hinf.toml: TP model, T1-Q, effort weight 10, the IPM)
designed twice: on the nominal aircraft (636.9 slug, x_cg = 0.35 c̄), and with
``[lmi.coverage]`` over mass 600–680 slug (±6 %) and x_cg 0.30–0.38 c̄ (4 corners, each
corner's Jacobians fitted on the nominal weighting functions).  For both laws: γ, the design's
wall time, and the frozen loops' H∞ norm (python-control, 3 points per premise) on the nominal
model and on every corner's; each corner's fit residual; then both laws fly the recipe's two
manoeuvres on the nonlinear F-16 at every corner (converged integrations; the corner's own trim
at the recipe's initial state).

Writes bench/results/coverage_f16.json.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

from records import emit, load_now

from tsdesign.lmi import frozen_hinf
from tsdesign.parallel import default_workers
from tsdesign.recipe import load_recipe
from tsdesign.sim.laws import PDCLaw
from tsdesign.stages import (
    build_polytope,
    fly_recipe,
    initial_trim,
    law_offsets,
    synthesize_recipe,
)

COVERAGE = '[lmi.coverage]\n"mass.mass_slug" = [600.0, 680.0]\n"mass.xcg_mac" = [0.30, 0.38]\n\n[controller]'


def main() -> None:
    load0 = load_now()
    nominal = load_recipe("f16_mrc_hinf")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "f16_mrc_hinf_covered.toml"
        path.write_text(nominal.path.read_text().replace("[controller]", COVERAGE, 1))
        covered = load_recipe(path)
        step = build_polytope(nominal, progress=False)
        out: dict = {"coverage": {k: list(v) for k, v in covered.lmi.coverage.items()}, "designs": {}}
        t0 = time.perf_counter()
        ref, aug, d_nom = synthesize_recipe(nominal, step, progress=False)
        t_nom = time.perf_counter() - t0
        corners: list = []
        t0 = time.perf_counter()
        _, _, d_cov = synthesize_recipe(covered, step, progress=False, covered=corners)
        t_cov = time.perf_counter() - t0
    corner_augs = {c.label: c.augmented for c in corners}
    out["corners"] = [c.as_dict() for c in corners]
    out["nominal_tp_grid_error"] = step.tp.grid_error
    for name, d, wall in (("nominal", d_nom, t_nom), ("covered", d_cov, t_cov)):
        fro = {"nominal model": frozen_hinf(d, aug, 3)}
        fro.update({lab: frozen_hinf(d, a, 3) for lab, a in corner_augs.items()})
        out["designs"][name] = {
            "gamma": d.gamma, "status": d.status.value, "mu": d.mu, "wall_s": round(wall, 1),
            "lmis": d.n_lmis, "solves": len(d.mu_search),
            "frozen_max": {k: round(v["max"], 4) for k, v in fro.items()},
            "frozen_unstable": {k: v["unstable"] for k, v in fro.items()},
            "max_frozen_over_gamma": round(max(v["max"] for v in fro.values()) / d.gamma, 4)}
    # both laws on the nonlinear aircraft at every corner
    ss, cs = nominal.require("simulation"), nominal.controller
    flights: dict = {}
    for c in corners:
        plant = dataclasses.replace(nominal.plant, overrides={**(nominal.plant.overrides or {}), **c.overrides}).build()
        cstep = dataclasses.replace(step, plant=plant)
        trim = initial_trim(plant, ss)
        offset = law_offsets(cs.offsets, cstep, plant, trim)
        laws = {name: PDCLaw(d, step.ts_model, offset=offset, name=name)
                for name, d in (("nominal", d_nom), ("covered", d_cov))}
        runs = fly_recipe(nominal, cstep, ref, laws, trim=trim, progress=False, workers=default_workers())
        flights[c.label] = {man: {law: {"status": r.status, "converged": r.integration["converged"],
                                        "peak_error": {k: round(v["peak_error"], 3)
                                                       for k, v in r.metrics()["channels"].items()}}
                                  for law, r in per.items()} for man, per in runs.items()}
    out["flights_at_corners"] = flights
    emit("coverage_f16", out, load_before=load0)


if __name__ == "__main__":
    main()
