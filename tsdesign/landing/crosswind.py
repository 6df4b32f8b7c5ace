"""The crosswind capability of an autoland, as the benchmark scores it ([CALC] §1;
docs/a310_benchmark.md §7): the largest crosswind K at which both

* step 1, the **average risk**: every parameter dispersed by Table 5 with the crosswind's range
  widened to ±K (``LandingSettings.crosswind_max_kt``), and
* step 2, the **limit risk**: the crosswind fixed at K in every run, the rest dispersed,

meet Table 6, read as the benchmark reads them (a Gaussian fitted to each output, its tail
against the threshold; :func:`~.calc_risk.calc_risks`).  The levels are searched upwards and the
search stops at the first level that fails: the capability is the last level before it (a
capability assumes risk grows with the crosswind; the levels above the first failure are not
flown).  The limit step fixes the crosswind at +K (from the left); the benchmark's scripts do the
same.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ..errors import InvalidInput
from .calc_risk import calc_risks

__all__ = ["CROSSWIND_LEVELS_KT", "crosswind_capability", "meets_table6"]

CROSSWIND_LEVELS_KT = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0)


def meets_table6(risks: list[dict[str, Any]], step: str) -> tuple[bool, list[str]]:
    """(whether every Table 6 risk of ``step`` is met, the events that are not): a risk with a
    threshold for the step is met when its Gaussian margin is ≥ 0; one without a Gaussian reading
    (a run lost) is not; one not evaluated (a longitudinal plant's lateral risks) is left out."""
    missed = []
    for r in risks:
        threshold = r["threshold_limit"] if step == "limit" else r["threshold_average"]
        if threshold is None or (r["mean"] is None and r["violations"] is None):
            continue
        if r["margin_decades"] is None or r["margin_decades"] < 0:
            missed.append(r["event"])
    return not missed, missed


def crosswind_capability(bundle, *, runs: int, seed: int, levels=CROSSWIND_LEVELS_KT, workers: int = 1,
                         scheduler: str | None = None, batch_size: int | None = None,
                         progress: bool | None = None) -> dict[str, Any]:
    """The capability search (module docstring) for the landing ``bundle`` (its settings must draw
    the "calc" dispersions): per level its two campaigns' ``calc_risks`` and verdicts, and
    ``crosswind_capability_kt`` (None: the first level already fails)."""
    from .campaign import DEFAULT_BATCH_SIZE, run_campaign

    s = bundle.settings
    if s.dispersions != "calc":
        raise InvalidInput(f"the crosswind capability is read on the 'calc' dispersions, this campaign draws "
                           f"{s.dispersions!r} (use --protocol calc or --dispersions calc)")
    levels = [float(k) for k in levels]
    if not levels or any(not 0 < k <= 60 for k in levels) or sorted(levels) != levels:
        raise InvalidInput(f"crosswind levels must be increasing numbers in (0, 60] kt, got {levels}")
    rows, capability = [], None
    for k in levels:
        row: dict[str, Any] = {"crosswind_kt": k}
        for step, settings in (("average", dataclasses.replace(s, crosswind_max_kt=k, limits=())),
                               ("limit", dataclasses.replace(s, limits=(("crosswind_kt", k),)))):
            camp = run_campaign(dataclasses.replace(bundle, settings=settings), runs, seed, workers=workers,
                                scheduler=scheduler, batch_size=batch_size or DEFAULT_BATCH_SIZE, progress=progress)
            risks = calc_risks(camp["runs"], step=step)
            ok, missed = meets_table6(risks, step)
            row[step] = {"met": ok, "missed": missed, "calc_risks": risks,
                         "touched_down": sum(r["status"] == "touched down" for r in camp["runs"]),
                         "runs": len(camp["runs"]), "wall_s": camp["wall_s"]}
        rows.append(row)
        if not (row["average"]["met"] and row["limit"]["met"]):
            break
        capability = k
    return {"crosswind_capability_kt": capability, "levels": rows, "runs_per_campaign": runs, "seed": seed,
            "searched_kt": levels}
