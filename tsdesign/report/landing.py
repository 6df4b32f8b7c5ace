"""The landing-campaign report: touchdown scatter with the requirement box,
sink-rate histogram with its limit, violation probabilities with their
Clopper–Pearson intervals, the design's certificate and run times."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..landing.benchmark import DISPERSIONS, MEAN_SINK_RATE_LIMIT_M_S, REQUIREMENTS
from ..landing.risk import violation_table
from .html import HtmlReport, figure_png

__all__ = ["landing_report", "touchdown_figure"]


def touchdown_figure(runs: list[dict[str, Any]]):
    """Touchdown point × sink rate (the longitudinal requirements' box) and the sink-rate histogram."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4))
    ax = fig.subplots(1, 2)
    down = [r for r in runs if r["status"] == "touched down"]
    x = np.array([r["touchdown_x_m"] for r in down])
    v = np.array([r["sink_rate_m_s"] for r in down])
    lim_x, lim_v = REQUIREMENTS[0], REQUIREMENTS[1]
    ax[0].plot(x, v, "k.", ms=4)
    ax[0].add_patch(_box(lim_x.low, 0.0, lim_x.high - lim_x.low, lim_v.high))
    ax[0].set_xlabel("touchdown point past the threshold [m]")
    ax[0].set_ylabel("sink rate at touchdown [m/s]")
    ax[0].set_title(f"{len(down)} of {len(runs)} runs touched down")
    if v.size:
        ax[1].hist(v, bins=min(30, max(5, v.size // 5)), color="0.6")
    ax[1].axvline(lim_v.high, color="r", label="limit 12 ft/s")
    ax[1].axvline(MEAN_SINK_RATE_LIMIT_M_S, color="r", ls="--", label="mean limit 10 ft/s")
    ax[1].set_xlabel("sink rate at touchdown [m/s]")
    ax[1].set_ylabel("runs")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def _box(x0: float, y0: float, w: float, h: float):
    from matplotlib.patches import Rectangle

    return Rectangle((x0, y0), w, h, fill=False, ec="g", lw=1.2, label="requirements")


def landing_report(path: str | Path, *, title: str, campaign: dict[str, Any], nominal: list[dict[str, Any]],
                   design, timings: dict[str, float], seed: int) -> Path:
    """Write the campaign's HTML report."""
    runs = campaign["runs"]
    rep = HtmlReport(title)
    rep.heading("Summary")
    down = sum(1 for r in runs if r["status"] == "touched down")
    rep.table(["item", "value"], [["runs", len(runs)], ["seed", seed], ["touched down", down],
                                  ["workers / scheduler", f"{campaign['workers']} / {campaign['scheduler'] or '-'}"],
                                  ["batch size", campaign["batch_size"]]])
    rep.paragraph("Plant: the A310's plane of symmetry with the along-track position (longitudinal channel): the "
                  "lateral requirements are not evaluated, and each run's crosswind and runway slope are drawn "
                  "and recorded but not flown. A run that does not touch down (or whose integration does not "
                  "converge) counts as violating every evaluated requirement.", cls="note")
    rep.heading("Nominal landings")
    rep.table(["case", "status", "touchdown x m", "sink rate m/s", "integration converged"],
              [[r.get("case", "-"), r["status"][:160], _num(r["touchdown_x_m"]), _num(r["sink_rate_m_s"]),
                r.get("converged")] for r in nominal])
    rep.heading("Violation probabilities")
    rep.table(["requirement", "runs evaluated", "violations", "estimate", "95 % Clopper-Pearson interval", "note"],
              [[v["requirement"], v["evaluated"], "-" if v["violations"] is None else v["violations"],
                "-" if v["probability"] is None else f"{v['probability']:.3g}",
                "-" if v["interval"] is None else f"[{v['interval'][0]:.3g}, {v['interval'][1]:.3g}]", v["note"]]
               for v in violation_table(runs)])
    sinks = [r["sink_rate_m_s"] for r in runs if r["status"] == "touched down"]
    if sinks:
        rep.paragraph(f"Mean sink rate at touchdown {np.mean(sinks):.3g} m/s (requirement: below "
                      f"{MEAN_SINK_RATE_LIMIT_M_S:.3g} m/s = 10 ft/s on average).")
    rep.image(figure_png(touchdown_figure(runs)), "touchdown point and sink rate (green: the requirements)")
    rep.heading("Dispersions")
    rep.table(["parameter", "law"], [[k, v] for k, v in DISPERSIONS.items()])
    rep.heading("Controller")
    rep.paragraph(f"Condition {design.condition}, gamma {design.gamma:.4g} ({design.status.value}): "
                  f"{design.certifies}.")
    for kind, params in (design.constraints or {}).items():
        rep.paragraph(f"Constraint {kind}: {params}")
    rep.heading("Run times")
    rep.table(["stage", "wall time s"], [[k, float(v)] for k, v in timings.items()])
    return rep.write(path)


def _num(v: float) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"
