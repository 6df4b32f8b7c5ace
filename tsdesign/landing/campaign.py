"""Monte Carlo landing campaigns, serially or on Dask.

``run_campaign(bundle, runs, seed, workers=..., scheduler=...)`` flies
``runs`` landings whose parameters come from
:func:`~tsdesign.landing.benchmark.draw_runs` (one random stream per run
index), in batches.  With ``workers`` > 1 or a ``scheduler`` address the
batches go to Dask (``dask.distributed``: a LocalCluster of that many
single-threaded worker processes, or the cluster at the address).  A run's
result depends only on its parameters, so the campaign's results for a seed
are identical whatever the batch size and the number of workers
(``tests/test_landing.py``).

A batch is flown as arrays of shape (runs, states)
(:func:`~tsdesign.landing.flight.fly_landings`, :func:`~tsdesign.sim.closed_loop.closed_loop_batch`);
a run the batched integration cannot converge is re-flown by the
single-run runtime (on Dask as its own task, so that the hard runs of one
batch spread over the workers instead of holding up one of them).  Both
depend on the run alone, so the batching changes the wall time, never a
result.
"""

from __future__ import annotations

import time
from typing import Any

from ..errors import InvalidInput
from ..progress import progress_bar
from .benchmark import draw_runs
from .flight import AutolandDesign, fly_landing, fly_landings, refly_landing

__all__ = ["DEFAULT_BATCH_SIZE", "RUN_RECORD_BYTES", "check_campaign", "check_scheduler", "fly_batch", "run_campaign"]


# Landings per batch: the integrator's own numpy calls (W-matrices, masks, the guard's eigenvalues)
# cost per call whatever the batch, so bigger batches pay.  Measured on campaign 0 with the numpy
# right-hand side (~0.7 ms per call plus ~1.7 us per run): 0.24 s per landing in a batch of 250, 0.19 s
# in a batch of 500 (one process); on Dask with 2 workers 1000 landings took 160 s in batches of 250
# and 129 s in batches of 500.  With the compiled right-hand side (landing/compiled.py: ~30 us per
# call) a batch of 500 takes ~0.11 s per landing.  A batch of 500 holds ~0.7 GB of trajectories.
DEFAULT_BATCH_SIZE = 500

# The LocalCluster's workers run without Dask's statistical profiler (a stack sample of the task's
# thread every 10 ms): a batch's right-hand sides are thousands of small numpy calls, and with it a
# batch of 250 took 74-82 s inside a worker against 70-77 s without (pairs run back to back).
# Given to each worker's Nanny as its configuration (worker_config), not set in this process.
WORKER_PROFILE_OFF = {"worker": {"profile": {"enabled": False}}}


def worker_config() -> dict[str, Any]:
    """This process's ``distributed`` configuration with the workers' profiler off.  The Nanny
    merges its ``config`` one level deep only, so the whole ``distributed`` section is given."""
    import dask.config
    import distributed  # noqa: F401 - importing it puts its defaults into dask's configuration

    return {"distributed": dask.config.merge(dask.config.get("distributed"), WORKER_PROFILE_OFF)}


def fly_batch(bundle: AutolandDesign, params: list[dict[str, Any]], *, vectorised: bool = True,
              refly: bool = True) -> list[dict[str, Any]]:
    """Fly the landings of one batch (a module-level function: Dask ships it to workers):
    as one (runs, states) batch, or one after the other (``vectorised=False``, the
    single-run runtime throughout).  ``refly=False``: the runs the batch cannot converge
    come back marked ``"refly"`` (:func:`~tsdesign.landing.flight.fly_landings`)."""
    return fly_landings(bundle, params, refly=refly) if vectorised else [fly_landing(bundle, p) for p in params]


SCHEDULER_TIMEOUT_S = 5.0  # how long the up-front check waits for a scheduler to answer
RUN_RECORD_BYTES = 10_000  # a run's record held by a campaign (its dict, its JSON and CSV rows), measured ~6 kB


def check_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
    """Refuse, before any work, a Dask scheduler address that does not answer: one TCP
    connection to its host and port within ``timeout_s``."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or parts.port is None:
        raise InvalidInput(f"--scheduler {address!r}: expected tcp://HOST:PORT (or tls://HOST:PORT) of a running "
                           "Dask scheduler")
    try:
        socket.create_connection((parts.hostname, parts.port), timeout=timeout_s).close()
    except OSError as exc:
        raise InvalidInput(f"--scheduler {address}: no Dask scheduler answers there within {timeout_s:g} s "
                           f"({exc.strerror or exc}); start one (`dask scheduler`) or leave --scheduler out "
                           "to run on this machine") from None


def check_campaign(runs: int, batch_size: int, workers: int, scheduler: str | None) -> None:
    """The campaign's arguments, checked before any work: integers in range, a scheduler that
    answers, records that fit in memory (:mod:`tsdesign.budget`)."""
    from ..budget import check_fits

    for name, v in (("--runs", runs), ("--batch-size", batch_size), ("--workers", workers)):
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise InvalidInput(f"{name} must be an integer >= 1, got {v!r}")
    check_fits("--runs", runs, runs * RUN_RECORD_BYTES, f"the records of {runs} landings",
               allowed="fly fewer runs")
    if scheduler is not None:
        check_scheduler(scheduler)


def run_campaign(bundle: AutolandDesign, runs: int, seed: int, *, workers: int = 1, scheduler: str | None = None,
                 batch_size: int = DEFAULT_BATCH_SIZE, progress: bool | None = None,
                 vectorised: bool = True) -> dict[str, Any]:
    """Fly ``runs`` landings of the campaign ``seed`` (module docstring); returns
    {"runs": [...] in run order, "wall_s", "workers", "scheduler", "batch_size"}.
    On Dask, ``batch_size`` is an upper bound: the runs are split so that every
    worker gets a batch (the results do not depend on it).
    ``vectorised=False`` flies every run by the single-run runtime (the reference
    the batched path is measured against, ``bench/landing_mc.py``)."""
    if not (isinstance(batch_size, int) and batch_size >= 1):
        raise InvalidInput(f"batch_size must be an integer >= 1, got {batch_size!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise InvalidInput(f"workers must be an integer >= 1, got {workers!r}")
    params = draw_runs(runs, seed, dispersions=bundle.settings.dispersions, limits=dict(bundle.settings.limits),
                       crosswind_max_kt=bundle.settings.crosswind_max_kt)
    on_dask = workers > 1 or scheduler is not None
    if on_dask:  # every worker gets a batch: batch_size is an upper bound
        batch_size = min(batch_size, max(1, -(-len(params) // max(workers, 2))))
    batches = [params[k:k + batch_size] for k in range(0, len(params), batch_size)]
    t0 = time.perf_counter()
    bar = progress_bar(len(batches), progress, unit="task" if on_dask else "batch",
                       desc=f"landings ({runs} runs{': batches, then runs re-flown' if on_dask else ''})")
    results: list[list[dict[str, Any]]] = [[] for _ in batches]
    try:
        if not on_dask:
            for k, b in enumerate(batches):
                results[k] = fly_batch(bundle, b, vectorised=vectorised)
                if bar is not None:
                    bar.update(1)
        else:
            from dask.distributed import Client, LocalCluster, as_completed

            cluster = None if scheduler is not None else LocalCluster(n_workers=workers, threads_per_worker=1,
                                                                     processes=True, dashboard_address=None,
                                                                     config=worker_config())
            try:
                with Client(scheduler if scheduler is not None else cluster) as client:
                    shared = client.scatter(bundle, broadcast=True)
                    futures = {client.submit(fly_batch, shared, b, vectorised=vectorised, refly=False, pure=False):
                               (k, None) for k, b in enumerate(batches)}
                    done = as_completed(futures)
                    for f in done:
                        k, i = futures[f]
                        if i is not None:  # a re-flown run
                            results[k][i] = f.result()
                        else:
                            results[k] = f.result()
                            for j, r in enumerate(results[k]):  # each run to re-fly as its own task
                                if r.pop("refly", False):
                                    g = client.submit(refly_landing, shared, batches[k][j], pure=False)
                                    futures[g] = (k, j)
                                    done.add(g)
                                    if bar is not None:
                                        bar.total += 1
                                        bar.refresh()
                        if bar is not None:
                            bar.update(1)
            finally:
                if cluster is not None:
                    cluster.close()
    finally:
        if bar is not None:
            bar.close()
    flat = [r for batch in results for r in batch]
    return {"runs": flat, "wall_s": time.perf_counter() - t0, "workers": workers, "scheduler": scheduler,
            "batch_size": batch_size}


def core_seconds_per_landing(settings) -> str:
    """What one batched landing costs with ``settings`` (LandingSettings), as the campaign's cost line
    says it (measured on this machine's class: the compiled kernels about 0.05 core-seconds, the
    baseline's under its protocol about 0.06 on two busy cores; the numpy loop that an ILS block or
    the benchmark's wind build-up keep a TS law on, 0.4-4)."""
    if settings.law == "calc-baseline":
        return "a batched landing of the benchmark's baseline takes about 0.06 core-seconds (compiled)"
    numpy = settings.ils_model == "calc" or settings.ils_noise_ua is not None or settings.wind_profile == "calc"
    return ("a batched 6-DOF landing takes about 0.4 core-seconds in batches of 500 and up to 4 in small ones (the "
            "loop runs on numpy: a TS law read through the ILS block or in the wind build-up is outside the "
            "compiled kernel)" if numpy else
            "a batched 6-DOF landing takes about 0.05 core-seconds")
