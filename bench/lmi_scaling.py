"""LMI synthesis scaling: build and solve time against the number of rules.

Prints JSON with the machine load (``os.getloadavg()``) before and after;
the machine is shared, so compare figures as ratios within one run.  The
plants are F-16 TP models of the paper's box ([C] §3.2) with the reference
model of §3.3 (A_m = −0.2 I, B_m = 0.2 I, outputs V, h):

  r = 1   the trim linearisation at the box centre (TSModel.from_lti)
  r = 4   TP over (V, h) only, one singular value per mode
  r = 16  the paper's model: TP over (V, α, θ, h), keep 1
  r = 54  TP over (V, α, θ, h), keep 2 (3, 3, 3, 2 weights: relative error 4.5e-3)
  r = 64  TP over (V, α, θ, h), keep (3, 3, 1, 1)

for "T1-Q" and "T1-phi" (φ = 0.5 1/s; r ≤ 16) at μ = 0.1, with the block-SDP
interior-point solver (TSDESIGN_IPM) and, for r ≤ 4, Clarabel beside it.
Build = assembling the solver's data (direct assembly, tsdesign.lmi.direct, for
the IPM; cvxpy canonicalisation for Clarabel and with --cvxpy), solve = the solver.

Modes:
  (default)   the scaling table, then the r = 16 T1-Q automatic μ search
  --quick     r ≤ 16, no search
  --threads   r = 16 T1-Q one μ with 1 and with 2 BLAS threads (the measurement
              behind tsdesign.lmi.sdp.BLAS_THREADS)
  --loaded    r = 16 T1-Q one μ on the idle machine, then with one CPU-bound
              process started here (a busy loop), and the ratio (target ≤ 2);
              with --a310 on the A310-size instance (whose Schur matrix is factored
              on tsdesign.lmi.sdp.FACTOR_THREADS threads)
  --assembly  r = 16 T1-Q one μ with direct assembly and with cvxpy (same solver)
  --r64       r = 64 T1-Q one μ only (TP build time reported separately)
  --r54       the same for the 54-vertex model
  --mu M      with --r64 or --r54: that μ instead of 0.1 (r = 64 is infeasible at 0.1)
  --a310      an A310-size instance: a random 16-rule TS plant with 16 states and
              4 inputs tracking 2 outputs (augmented state 20), T1-Q one μ
  --search    the r = 16 T1-Q automatic μ search only
  --a310 --factor-threads   the same, then again with the Schur matrix factored on one thread
  --conditions  the capabilities beside plain T1-Q/quadratic on the r = 4 and r = 16 F-16 models:
              a disturbance input with an H2 bound, a sampled design (50 Hz), the damping
              sector under T1-Q, a rate bound on the elevator (its lag in the design model),
              a bound on every vertex gain, a high-pass weight on the elevator's command,
              the coverage of a second vertex set, and the observer of q from V, α, θ, h
  --schur     one Schur-complement evaluation (random X, S ≻ 0) with the structured
              form (tsdesign.lmi.kron_schur) and with the general formula, on the
              r = 16 F-16 and the A310-size T1-Q problems at μ = 0.1 (best of 3)

Targets (2 cores): r = 16 one μ ≤ 5 s wall including the build; the
μ search ≤ 25 s; r = 64 one μ ≤ 60 s and ≤ 4 GB.
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np
from records import emit, load_now

import tsdesign
from tsdesign.lmi import ReferenceModel, model_reference, synthesize
from tsdesign.polytope import JacobianSampler, TSModel, nearest_trim, tp_transform

BOX = {"V": (100.0, 160.0), "alpha": (-np.pi / 18, np.pi / 12), "theta": (-np.pi / 18, np.pi / 12),
       "h": (2000.0, 4100.0)}
REF = ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2))
TARGETS = {"r16_one_mu_wall_s": 5.0, "r16_mu_search_wall_s": 25.0, "r64_one_mu_wall_s": 60.0, "r64_peak_GB": 4.0,
           "loaded_over_idle": 2.0}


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
        keep = {16: 1, 54: 2, 64: [3, 3, 1, 1]}[r]
    sampler = JacobianSampler(model, tuple(box), nearest_trim(fam))
    res = tp_transform(sampler, box, 11, keep=keep, hull="rno-ino", progress=False)
    assert res.n_vertices == r, (r, res.n_vertices)
    return res.ts_model


def a310_size(seed: int = 0):
    """A random 16-rule TS plant of the A310 autoland's size: 16 states, 4 inputs,
    2 tracked outputs (augmented state 16 + 2 reference + 2 integral = 20), rules
    on a 4 × 4 grid of two premises, vertices within ±10 % of a stabilisable pair."""
    from tsdesign.polytope import GridWeights

    rng = np.random.default_rng(seed)
    n, m = 16, 4
    A0 = rng.standard_normal((n, n)) / np.sqrt(n)
    A0 -= (np.max(np.linalg.eigvals(A0).real) + 0.1) * np.eye(n)
    B0 = rng.standard_normal((n, m))
    A = np.stack([A0 + 0.1 * rng.standard_normal((n, n)) / np.sqrt(n) for _ in range(16)])
    B = np.stack([B0 + 0.1 * rng.standard_normal((n, m)) for _ in range(16)])
    names = tuple(f"x{k}" for k in range(n))
    w = [GridWeights(p, np.linspace(-1.0, 1.0, 4), np.eye(4)) for p in ("x0", "x1")]
    ts = TSModel(A, B, w, names, tuple(f"u{k}" for k in range(m)), premise_states=("x0", "x1"))
    return model_reference(ts, REF, outputs=["x2", "x3"])


def one(aug, condition: str, solver: str, mu=0.1, assembly: str = "auto", **options) -> dict:
    t0 = time.perf_counter()
    d = synthesize(aug, condition=condition, mu=mu, phi=0.5 if condition == "T1-phi" else None, solver=solver,
                   throw=False, progress=False, solver_options=options or None, assembly=assembly)
    return {"condition": condition, "solver": d.solver, "assembly": assembly, "status": d.status.value,
            "gamma": None if not d.ok else round(d.gamma, 6), "mu": d.mu, "n_lmis": d.n_lmis,
            "build_s": round(d.compile_time_s, 2), "solve_s": round(d.solve_time_s, 2),
            "iterations": d.iterations, "wall_s": round(time.perf_counter() - t0, 2),
            "peak_rss_GB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 2), **options}


def labelled(label: str, aug, condition: str, solver: str = "TSDESIGN_IPM", **kw) -> dict:
    """One design with the capability's arguments ``kw`` (synthesize's), timed and labelled."""
    t0 = time.perf_counter()
    d = synthesize(aug, condition=condition, solver=solver, throw=False, progress=False,
                   **({"mu": 0.1} if condition.startswith("T1") else {}), **kw)
    return {"label": label, "condition": condition, "solver": d.solver, "status": d.status.value,
            "gamma": None if not d.ok else round(d.gamma, 6), "n_lmis": d.n_lmis, "lmi_size": d.lmi_size,
            "build_s": round(d.compile_time_s, 2), "solve_s": round(d.solve_time_s, 2), "iterations": d.iterations,
            "wall_s": round(time.perf_counter() - t0, 2),
            "peak_rss_GB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 2)}


def conditions_rows(model) -> list[dict]:
    """The --conditions rows (module docstring)."""
    from tsdesign.lmi import InputBounds, PoleRegion, frozen_h2
    from tsdesign.lmi.frequency_weights import CommandWeight
    from tsdesign.lmi.observer import design_observer
    from tsdesign.polytope import with_actuator_lags

    rows = []
    for r in (4, 16):
        first = len(rows)
        ts = plant(model, r)
        aug = model_reference(ts, REF, outputs=["V", "h"])
        rows.append(labelled(f"r = {r}: quadratic", aug, "quadratic"))
        rows.append(labelled(f"r = {r}: T1-Q", aug, "T1-Q"))
        bw = np.zeros((ts.n_states, 1))
        bw[ts.state_names.index("alpha"), 0] = 1.0  # a gust on alpha's rate, rad/s per unit
        dist = model_reference(ts, REF, outputs=["V", "h"], disturbance_input=bw, disturbance_names=["gust_alpha"])
        free = synthesize(dist, condition="quadratic", solver="TSDESIGN_IPM", throw=False, progress=False)
        rows.append(labelled(f"r = {r}: quadratic, gust on alpha in the H-infinity channel", dist, "quadratic"))
        if free.ok:
            nu = 0.7 * frozen_h2(free, dist, grid=3)["max"]
            rows.append(labelled(f"r = {r}: quadratic, H2 bound 0.7x the free design's ({nu:.4g})", dist,
                                 "quadratic", h2_bound=nu))
        rows.append(labelled(f"r = {r}: quadratic sampled at 50 Hz", aug, "quadratic", sample_time_s=0.02))
        rows.append(labelled(f"r = {r}: T1-Q, damping sector 60 deg", aug, "T1-Q",
                             pole_region=PoleRegion(max_angle_deg=60.0)))
        lags = model_reference(with_actuator_lags(ts, {"elevator": 1.0 / 20.2, "throttle": 0.0}), REF,
                               outputs=["V", "h"])
        rows.append(labelled(f"r = {r}: T1-Q, elevator lag in the model", lags, "T1-Q"))
        rows.append(labelled(f"r = {r}: T1-Q, elevator rate 60 deg/s from V ±5 m/s, h ±20 m", lags, "T1-Q",
                             input_bounds=InputBounds({}, {"V": 5.0, "h": 20.0}, rates={"elevator": np.radians(60)})))
        plain = synthesize(aug, condition="quadratic", solver="TSDESIGN_IPM", throw=False, progress=False)
        if plain.ok:
            kappa = 0.5 * max(float(np.linalg.norm(K, 2)) for K in plain.K)
            rows.append(labelled(f"r = {r}: quadratic, every vertex gain ‖K_i‖ ≤ {kappa:.3g} (half the free "
                                 "design's largest)", aug, "quadratic", gain_bound=kappa))
        rows.append(labelled(f"r = {r}: quadratic, elevator command weight 100·s/(s + 12.6)", aug, "quadratic",
                             command_weights=[CommandWeight("elevator", gain=100.0, corner_rad_s=12.6)]))
        other = model_reference(dataclasses.replace(ts, A=1.05 * ts.A), REF, outputs=["V", "h"])
        rows.append(labelled(f"r = {r}: T1-Q covering a second vertex set (the vertices' A x 1.05)", aug, "T1-Q",
                             coverage=[other], coverage_labels=["A x 1.05"]))
        t0 = time.perf_counter()
        obs = design_observer(ts, ["V", "alpha", "theta", "h"], decay_rad_s=2.0)
        rows.append({"label": f"r = {r}: observer of q (decay 2 rad/s)", "condition": "observer (O-2)",
                     "solver": "CLARABEL", "status": "verified", "gamma": None, "n_lmis": 2 * r + 1,
                     "wall_s": round(time.perf_counter() - t0, 2), "gain_bound": round(obs.gain_bound, 4)})
        for row in rows[first:]:
            print(json.dumps(row), file=sys.stderr)
    return rows


def _busy() -> subprocess.Popen:
    """One CPU-bound process (a pure-Python busy loop), as another user's job would be."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def mu_search(model) -> dict:
    """The r = 16 T1-Q design with the automatic μ search (what `make demo` runs first)."""
    aug = model_reference(plant(model, 16), REF, outputs=["V", "h"])
    t0 = time.perf_counter()
    d = synthesize(aug, condition="T1-Q", mu=None, solver="TSDESIGN_IPM", throw=False, progress=False)
    return {"wall_s": round(time.perf_counter() - t0, 2), "status": d.status.value, "gamma": d.gamma,
            "mu": d.mu, "build_s": round(d.compile_time_s, 2), "solve_s": round(d.solve_time_s, 2),
            "points": [{k: v for k, v in t.items() if k in ("mu", "gamma", "status", "solve_s", "iterations")}
                       for t in d.mu_search]}


def schur_times(aug, repeats: int = 3) -> dict:
    """Seconds for one Schur matrix, structured and general, and their largest relative difference."""
    from tsdesign.lmi.conditions import make_condition
    from tsdesign.lmi.direct import DirectProblem

    dp = DirectProblem(aug, make_condition("T1-Q"), 1e-6, "TSDESIGN_IPM", {})
    dp.mu.value = 0.1
    fast = dp.block_sdp()
    dp.structured = False
    slow = dp.block_sdp()
    X, Z = fast.random_iterates(0)
    out = {}
    for name, prob in (("structured_s", fast), ("general_s", slow)):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            M = prob.schur(X, Z)
            times.append(time.perf_counter() - t0)
        out[name] = round(min(times), 4)
        out.setdefault("_M", []).append(M)
    a, b = out.pop("_M")
    out["max_rel_difference"] = float(np.abs(a - b).max() / np.abs(b).max())
    out["blocks"] = sum(len(g.blocks) for g in fast.groups)
    return out


def record_name(argv: list[str]) -> str:
    """The record's name: lmi_scaling, then the mode's flags (``--r64 --mu 0.172`` -> lmi_scaling_r64_mu0.172)."""
    parts = ["lmi_scaling"]
    for a, b in zip(argv, argv[1:] + [""], strict=True):
        if a == "--mu":
            parts.append(f"mu{b}")
        elif a.startswith("--"):
            parts.append(a[2:].replace("-", "_"))
    return "_".join(parts)


def _done(out: dict, load0: list[float]) -> None:
    emit(record_name(sys.argv[1:]), out, load_before=load0)


def main() -> None:
    args = set(sys.argv[1:])
    model = tsdesign.load_aircraft("f16").model()
    load0 = load_now()
    out: dict = {"targets": TARGETS, "cpu_count": os.cpu_count()}
    if "--r64" in args or "--r54" in args:
        r = 64 if "--r64" in args else 54
        t0 = time.perf_counter()
        aug = model_reference(plant(model, r), REF, outputs=["V", "h"])
        out[f"r{r}_tp_build_s"] = round(time.perf_counter() - t0, 1)
        mu = float(sys.argv[sys.argv.index("--mu") + 1]) if "--mu" in sys.argv else 0.1
        rec = one(aug, "T1-Q", "TSDESIGN_IPM", mu=mu)
        rec["r"] = r
        out[f"r{r}"] = rec
        _done(out, load0)
        return
    if "--search" in args:
        out["f16_r16_T1-Q_mu_search"] = mu_search(model)
        _done(out, load0)
        return
    if "--conditions" in args:
        synthesize(model_reference(plant(model, 1), REF, outputs=["V", "h"]), condition="T1-Q", mu=0.1,
                   solver="TSDESIGN_IPM", progress=False)  # warm-up (imports, caches)
        out["conditions"] = conditions_rows(model)
        _done(out, load0)
        return
    if "--schur" in args:
        out["f16_r16"] = schur_times(model_reference(plant(model, 16), REF, outputs=["V", "h"]))
        out["a310_size"] = schur_times(a310_size())
        _done(out, load0)
        return
    if "--threads" in args or "--loaded" in args:
        aug = a310_size() if "--a310" in args else model_reference(plant(model, 16), REF, outputs=["V", "h"])
        out["instance"] = "a310_size" if "--a310" in args else "f16_r16"
        one(aug, "T1-Q", "TSDESIGN_IPM")  # warm-up (imports, caches)
        if "--threads" in args:
            out["threads"] = [one(aug, "T1-Q", "TSDESIGN_IPM", threads=t) for t in (1, 2, 1, 2)]
        if "--loaded" in args:
            idle = one(aug, "T1-Q", "TSDESIGN_IPM")
            p = _busy()
            try:
                time.sleep(1.0)
                loaded = one(aug, "T1-Q", "TSDESIGN_IPM")
            finally:
                p.kill()
            out["loaded"] = {"idle": idle, "with_one_busy_process": loaded,
                             "ratio_wall": round(loaded["wall_s"] / idle["wall_s"], 2)}
        _done(out, load0)
        return
    if "--assembly" in args or "--a310" in args:
        if "--assembly" in args:
            aug = model_reference(plant(model, 16), REF, outputs=["V", "h"])
            one(aug, "T1-Q", "TSDESIGN_IPM")  # warm-up (imports, caches)
            out["assembly"] = [one(aug, "T1-Q", "TSDESIGN_IPM", assembly=a) for a in ("direct", "cvxpy", "direct")]
        if "--a310" in args:
            one(model_reference(plant(model, 1), REF, outputs=["V", "h"]), "T1-Q", "TSDESIGN_IPM")  # imports
            aug = a310_size()
            rec = one(aug, "T1-Q", "TSDESIGN_IPM")
            rec.update(n_a=aug.n_a, r=aug.r)
            out["a310_size"] = rec
            if "--factor-threads" in args:  # the measurement behind tsdesign.lmi.sdp.FACTOR_THREADS
                out["a310_size_factor_on_1_thread"] = one(aug, "T1-Q", "TSDESIGN_IPM", factor_threads=1)
        _done(out, load0)
        return
    quick = "--quick" in args
    out["scaling"] = []
    for r in (1, 4, 16) if quick else (1, 4, 16, 64):
        aug = model_reference(plant(model, r), REF, outputs=["V", "h"])
        for cond in ("T1-Q", "T1-phi") if r < 64 else ("T1-Q",):  # T1-phi at r = 64: 64 P_k, ~3700 variables
            for solver in ["TSDESIGN_IPM"] + (["CLARABEL"] if r <= 4 else []):
                rec = one(aug, cond, solver)
                rec["r"] = r
                out["scaling"].append(rec)
                print(json.dumps(rec), file=sys.stderr)
    if not quick:
        out["f16_r16_T1-Q_mu_search"] = mu_search(model)
    _done(out, load0)


if __name__ == "__main__":
    main()
