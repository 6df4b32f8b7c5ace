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

Not yet batched in the array sense: a batch flies its runs one after the
other (the closed-loop runtime integrates one aircraft); the issue's
(runs, states) vectorisation is left open.
"""

from __future__ import annotations

import time
from typing import Any

from ..errors import InvalidInput
from ..progress import progress_bar
from .benchmark import draw_runs
from .flight import AutolandDesign, fly_landing

__all__ = ["run_campaign", "fly_batch"]


def fly_batch(bundle: AutolandDesign, params: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Fly the landings of one batch (a module-level function: Dask ships it to workers)."""
    return [fly_landing(bundle, p) for p in params]


def run_campaign(bundle: AutolandDesign, runs: int, seed: int, *, workers: int = 1, scheduler: str | None = None,
                 batch_size: int = 8, progress: bool | None = None) -> dict[str, Any]:
    """Fly ``runs`` landings of the campaign ``seed`` (module docstring); returns
    {"runs": [...] in run order, "wall_s", "workers", "scheduler", "batch_size"}."""
    if not (isinstance(batch_size, int) and batch_size >= 1):
        raise InvalidInput(f"batch_size must be an integer >= 1, got {batch_size!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise InvalidInput(f"workers must be an integer >= 1, got {workers!r}")
    params = draw_runs(runs, seed)
    batches = [params[k:k + batch_size] for k in range(0, len(params), batch_size)]
    t0 = time.perf_counter()
    bar = progress_bar(len(batches), progress, unit="batch", desc=f"landings ({runs} runs)")
    results: list[list[dict[str, Any]]] = [[] for _ in batches]
    try:
        if workers == 1 and scheduler is None:
            for k, b in enumerate(batches):
                results[k] = fly_batch(bundle, b)
                if bar is not None:
                    bar.update(1)
        else:
            from dask.distributed import Client, LocalCluster, as_completed

            cluster = None if scheduler is not None else LocalCluster(n_workers=workers, threads_per_worker=1,
                                                                     processes=True, dashboard_address=None)
            try:
                with Client(scheduler if scheduler is not None else cluster) as client:
                    shared = client.scatter(bundle, broadcast=True)
                    futures = {client.submit(fly_batch, shared, b, pure=False): k for k, b in enumerate(batches)}
                    for f in as_completed(futures):
                        results[futures[f]] = f.result()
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
