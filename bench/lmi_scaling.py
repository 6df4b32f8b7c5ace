"""LMI synthesis scaling: compile and solve time against the number of rules.

Prints JSON.  The plants are F-16 TP models of the paper's box ([C] §3.2)
with the reference model of §3.3 (A_m = −0.2 I, B_m = 0.2 I, outputs V, h):

  r = 1   the trim linearisation at the box centre (TSModel.from_lti)
  r = 4   TP over (V, h) only, one singular value per mode
  r = 16  the paper's model: TP over (V, α, θ, h), keep 1
  r = 64  TP over (V, α, θ, h), keep (3, 3, 1, 1)

for "T1-Q" and "T1-phi" (φ = 0.5 1/s; r ≤ 16) at μ = 0.1, with the block-SDP
interior-point solver (TSDESIGN_IPM) and, for r ≤ 4, Clarabel beside it;
then the F-16 16-rule "T1-Q" design with the automatic μ search.
Compile = cvxpy canonicalisation (first solve), solve = the solver.
Targets (2 cores): one μ for r = 16 ≤ 15 s, the μ search ≤ 60 s.

Usage: python bench/lmi_scaling.py [--quick | --search-only]
(--quick: r ≤ 16, no search; --search-only: the F-16 mu search only)
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

import tsdesign
from tsdesign.lmi import ReferenceModel, model_reference, synthesize
from tsdesign.polytope import JacobianSampler, TSModel, nearest_trim, tp_transform

BOX = {"V": (100.0, 160.0), "alpha": (-np.pi / 18, np.pi / 12), "theta": (-np.pi / 18, np.pi / 12),
       "h": (2000.0, 4100.0)}
REF = ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2))


def plant(model, r: int) -> TSModel:
    fam = model.trim_family(np.linspace(100, 160, 11), np.linspace(2000, 4100, 11))
    if r == 1:
        tr = model.trim(airspeed_m_s=130.0, altitude_m=3050.0)
        A, B = model.linearize(tr.x, tr.u)
        return TSModel.from_lti(A, B, state_names=model.state_names, input_names=model.input_names)
    if r == 4:
        box = {"V": BOX["V"], "h": BOX["h"]}
        keep = 1
    else:
        box = BOX
        keep = 1 if r == 16 else [3, 3, 1, 1]
    sampler = JacobianSampler(model, tuple(box), nearest_trim(fam))
    res = tp_transform(sampler, box, 11, keep=keep, hull="rno-ino", progress=False)
    assert res.n_vertices == r, (r, res.n_vertices)
    return res.ts_model


def one(aug, condition: str, solver: str, mu=0.1) -> dict:
    t0 = time.perf_counter()
    d = synthesize(aug, condition=condition, mu=mu, phi=0.5 if condition == "T1-phi" else None, solver=solver,
                   throw=False, progress=False)
    return {"condition": condition, "solver": d.solver, "status": d.status.value,
            "gamma": None if not d.ok else round(d.gamma, 6), "mu": d.mu, "n_lmis": d.n_lmis,
            "compile_s": round(d.compile_time_s, 2), "solve_s": round(d.solve_time_s, 2),
            "iterations": d.iterations, "wall_s": round(time.perf_counter() - t0, 2)}


def main() -> None:
    quick = "--quick" in sys.argv
    search_only = "--search-only" in sys.argv
    model = tsdesign.load_aircraft("f16").model()
    out: dict = {"targets": {"r16_one_mu_s": 15.0, "r16_mu_search_s": 60.0}, "scaling": []}
    for r in () if search_only else (1, 4, 16) if quick else (1, 4, 16, 64):
        aug = model_reference(plant(model, r), REF, outputs=["V", "h"])
        for cond in ("T1-Q", "T1-phi") if r < 64 else ("T1-Q",):  # T1-phi at r = 64: 64 P_k, ~3700 variables
            solvers = ["TSDESIGN_IPM"] + (["CLARABEL"] if r <= 4 else [])
            for solver in solvers:
                rec = one(aug, cond, solver)
                rec["r"] = r
                out["scaling"].append(rec)
                print(json.dumps(rec), file=sys.stderr)
    if not quick:
        aug = model_reference(plant(model, 16), REF, outputs=["V", "h"])
        t0 = time.perf_counter()
        d = synthesize(aug, condition="T1-Q", mu=None, solver="TSDESIGN_IPM", throw=False, progress=False)
        out["f16_r16_T1-Q_mu_search"] = {
            "wall_s": round(time.perf_counter() - t0, 2), "status": d.status.value, "gamma": d.gamma,
            "mu": d.mu, "compile_s": round(d.compile_time_s, 2), "solve_s": round(d.solve_time_s, 2),
            "points": [{k: v for k, v in t.items() if k in ("mu", "gamma", "status", "solve_s", "iterations")}
                       for t in d.mu_search]}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
