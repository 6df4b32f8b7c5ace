"""Wall time of a landing campaign (target: 1000 landings on 2 cores in <= 60 s).

Designs synthesis/a310_autoland.toml, then flies the same N landings (default
16; ``--runs N``):

* ``single``: one after the other by the single-run runtime (one process);
* ``batched``: as (runs, states) batches of ``--batch-size`` (default N) in one
  process (:func:`tsdesign.sim.closed_loop_batch`, ROS2 at two steps per output interval with
  up to two step halvings, tsdesign.landing.flight's BATCH_* constants; runs it
  cannot converge are re-flown by the single-run runtime, and are counted);
* ``batched_dask``: the same batches on a Dask LocalCluster of 2 workers
  (``--no-dask`` skips it).

Prints JSON and writes the record bench/results/landing_mc_runs<N>[_flags].json
(docs/results/landings.md): the wall times, the batched path's speed-up over the loop of
single runs, the per-landing times, the outcomes, how many runs fell back, and
the machine load before and after.  ``--batched-only`` skips the single-run
loop (large N); ``--dask-only`` runs the Dask path alone (the target:
``--runs 1000 --dask-only``, two batches of 500).

``--protocol calc`` flies the benchmark's protocol (tsdesign.landing.protocol) with the
law its measured-output rule admits, the benchmark's baseline (synthesis/a310_calc_baseline.toml);
``--protocol calc-true-states`` the same environment with ``--recipe NAME``'s law (default
a310_autoland_ils, which reads the ILS through its complementary filter).  The baseline's loop runs
on its compiled kernel (RK4 at one step per output interval, landing.flight.BASELINE_BATCH_METHOD); a TS
law read through the ILS block or in the wind build-up runs on numpy.  The protocol's target is
measured with ``--dask-only`` (its batches: ``--batch-size`` over the 2 workers).

Before timing, two landings are flown as a batch of two (``warm_up_s``): it compiles
the numba kernels the batched path uses (tsdesign/landing/compiled.py; about 14 s
on a machine's first use) or loads them from numba's on-disk cache (under a
second), and the Dask workers then load the cache it wrote.  The timed figures are
the steady state.
"""

from __future__ import annotations

import sys
import time

from records import emit, load_now

from tsdesign.autoland import design_autoland
from tsdesign.landing.campaign import run_campaign


def _arg(name: str, default: int) -> int:
    return int(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def _outcomes(camp) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in camp["runs"]:
        key = r["status"].split(":")[0]
        out[key] = out.get(key, 0) + 1
    return out


def _re_flown(camp) -> int:
    """How many runs the batched integration left to the single-run runtime."""
    return sum("did not converge" in str(r.get("integration", "")) for r in camp["runs"])


_FLAGS = ("--batched-only", "--dask-only", "--no-dask")
_VALUED = ("--runs", "--batch-size")
_NAMED = {"--protocol": ("tsdesign", "calc", "calc-true-states"), "--recipe": None}


def _check_args(argv: list[str]) -> None:
    """One line on stderr and exit status 1 for an argument this script does not take (before any work)."""
    k = 0
    while k < len(argv):
        a = argv[k]
        if a in ("-h", "--help"):
            print(__doc__)
            sys.exit(0)
        if a in _NAMED:
            v = argv[k + 1] if k + 1 < len(argv) else None
            allowed = _NAMED[a]
            if v is None or (allowed is not None and v not in allowed):
                sys.exit(f"landing_mc.py: {a} must be one of {allowed or 'a recipe name'}, got {v!r}")
            k += 2
            continue
        if a in _VALUED:
            v = argv[k + 1] if k + 1 < len(argv) else None
            if v is None or not v.isdigit() or int(v) < 1:
                sys.exit(f"landing_mc.py: {a} must be an integer >= 1, got {v!r}")
            k += 2
            continue
        if a not in _FLAGS:
            sys.exit(f"landing_mc.py: unknown argument {a!r}; allowed: {', '.join(_VALUED + tuple(_NAMED) + _FLAGS)} "
                     "(see --help)")
        k += 1


def main() -> None:
    _check_args(sys.argv[1:])
    runs = _arg("--runs", 16)
    batch = _arg("--batch-size", runs)
    protocol = sys.argv[sys.argv.index("--protocol") + 1] if "--protocol" in sys.argv else "tsdesign"
    recipe = (sys.argv[sys.argv.index("--recipe") + 1] if "--recipe" in sys.argv else
              {"tsdesign": "a310_autoland", "calc": "a310_calc_baseline",
               "calc-true-states": "a310_autoland_ils"}[protocol])
    load0 = load_now()
    t0 = time.perf_counter()
    bundle, _ = design_autoland(recipe, progress=False, protocol=protocol)
    target = ("1000 landings <= 60 s on 2 cores" if protocol == "tsdesign" else
              "2000 protocol landings <= 30 s on 2 cores")
    res: dict[str, object] = {"target": target, "protocol": protocol, "recipe": recipe, "runs": runs,
                              "batch_size": batch, "design_s": round(time.perf_counter() - t0, 1)}
    t0 = time.perf_counter()
    run_campaign(bundle, 2, seed=0, batch_size=2, progress=False)  # compiles or loads the kernels (docstring)
    res["warm_up_s"] = round(time.perf_counter() - t0, 1)
    dask_only = "--dask-only" in sys.argv
    if not dask_only:
        batched = run_campaign(bundle, runs, seed=0, batch_size=batch, progress=False)
        res["batched_s"] = round(batched["wall_s"], 1)
        res["batched_per_landing_s"] = round(batched["wall_s"] / runs, 2)
        res["fell_back_to_single_run"] = _re_flown(batched)
        res["outcomes_batched"] = _outcomes(batched)
    if "--batched-only" not in sys.argv and not dask_only:
        single = run_campaign(bundle, runs, seed=0, batch_size=batch, progress=False, vectorised=False)
        res["single_s"] = round(single["wall_s"], 1)
        res["single_per_landing_s"] = round(single["wall_s"] / runs, 2)
        res["speed_up_batched_over_single"] = round(single["wall_s"] / batched["wall_s"], 2)
        res["outcomes_single"] = _outcomes(single)
    if "--no-dask" not in sys.argv:
        dask = run_campaign(bundle, runs, seed=0, workers=2, batch_size=max(1, batch // 2), progress=False)
        res["batched_dask_2_workers_s"] = round(dask["wall_s"], 1)
        res["batched_dask_batch_size"] = dask["batch_size"]
        res["outcomes_dask"] = _outcomes(dask)
        res["dask_re_flown"] = _re_flown(dask)
    flags = [a[2:].replace("-", "_") for a in sys.argv[1:] if a in _FLAGS]
    if protocol != "tsdesign":
        flags.append(protocol.replace("-", "_"))
    if "--recipe" in sys.argv:
        flags.append(recipe)
    emit("_".join(["landing_mc", f"runs{runs}", *flags]), res, load_before=load0)


if __name__ == "__main__":
    main()
