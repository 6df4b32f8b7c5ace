"""``tsdesign risk``'s report: per Table 6 risk the estimates side by side (the Gaussian tail and
the Clopper–Pearson interval of the direct level-0 campaign, subset simulation, importance
sampling), and each subset run's levels as a figure."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .html import HtmlReport, figure_png

__all__ = ["levels_figure", "risk_report"]


def _p(v: Any) -> str:
    return "–" if v is None else f"{v:.3g}"


def levels_figure(row: dict[str, Any]):
    """The thresholds b_k of the subset run against the level, with the probability reached."""
    from matplotlib.figure import Figure

    lv = row["subset"]["levels"]
    fig = Figure(figsize=(7, 3))
    ax = fig.subplots(1, 2)
    ax[0].plot([x["level"] for x in lv], [x["threshold"] for x in lv], "o-")
    ax[0].axhline(0.0, color="r", lw=0.8)
    ax[0].set_xlabel("level")
    ax[0].set_ylabel("threshold b_k of g (SI)")
    p = np.cumprod([x["p_conditional"] for x in lv])
    ax[1].semilogy([x["level"] for x in lv], p, "o-")
    ax[1].set_xlabel("level")
    ax[1].set_ylabel("P(g ≤ b_k)")
    fig.suptitle(row["risk"], fontsize=9)
    fig.tight_layout()
    return fig


def risk_report(path: str | Path, results: dict[str, Any]) -> Path:
    rep = HtmlReport(f"Landing risks: {results['recipe']}")
    rep.paragraph(
        "Each risk by subset simulation over the dispersions mapped to standard normal variables "
        "(tsdesign.landing.rare), its level 0 a direct campaign of "
        f"{results['runs_per_level']} landings whose Gaussian tail (the benchmark's reading) and Clopper-Pearson "
        "interval stand beside it; importance sampling, when asked, centred at the most likely failure the subset "
        "run found. The turbulence and ILS-noise realisation is held (one seed for every sample): these are risks "
        "given that realisation, on tsdesign's campaign protocol (softer than the benchmark's: the law reads true "
        "states unless the recipe's ILS model says otherwise, runs start on the beams, the runway altitude is not "
        "dispersed); the outputs are the benchmark's, of the main gear.", cls="note")
    rows = []
    for r in results["risks"]:
        if "subset" not in r:
            rows.append([r["risk"], r["event"], "–", "–", "–", "–", "–", "–", r.get("note", "")])
            continue
        s, i = r["subset"], r.get("importance") or {}
        thr = " / ".join("–" if t is None else f"{t:.0e}" for t in (r["threshold_average"], r["threshold_limit"]))
        rows.append([r["risk"], r["event"], thr, _p(r["p_gaussian"]),
                     f"{r['direct_violations']}/{r['direct_runs']} [{_p(r['clopper_pearson_95'][0])}, "
                     f"{_p(r['clopper_pearson_95'][1])}]",
                     f"{_p(s['p'])} (c.o.v. {_p(s['cov'])}) [{_p(s['interval_95'][0])}, {_p(s['interval_95'][1])}]",
                     "–" if i.get("p") is None else f"{_p(i['p'])} (c.o.v. {_p(i['cov'])})",
                     r["landings"], r.get("note", "")])
    rep.table(["risk", "event", "threshold average / limit", "Gaussian tail (level 0)", "direct count, 95 %",
               "subset simulation", "importance sampling", "landings", "note"], rows)
    for r in results["risks"]:
        if "subset" in r:
            rep.image(figure_png(levels_figure(r)), f"{r['risk']}: the subset run's levels")
            if r.get("failed_samples"):
                keys = [k for k in r["failed_samples"][0] if k not in ("run", "disturbance_seed")]
                rep.paragraph(f"{r['risk']}: failed samples of the last level (parameters, SI)")
                rep.table(keys, [[f"{x[k]:.4g}" if isinstance(x[k], float) and math.isfinite(x[k]) else x[k]
                                  for k in keys] for x in r["failed_samples"]])
    return rep.write(path)
