"""``tsdesign crosswind``'s report: per crosswind level the two campaigns' Table 6 margins (the
benchmark's Gaussian reading) and the capability they give."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .html import HtmlReport, figure_png

__all__ = ["crosswind_figure", "crosswind_report"]


def crosswind_figure(results: dict[str, Any]):
    """Each risk's margin to Table 6 (decades; below 0: missed) against the crosswind level, the
    average step and the limit step side by side."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 2, sharey=True)
    levels = results["levels"]
    for ax, step in zip(axes, ("average", "limit"), strict=True):
        names = [r["risk"] for r in levels[0][step]["calc_risks"]]
        for j, name in enumerate(names):
            ks, ms = [], []
            for lv in levels:
                m = lv[step]["calc_risks"][j]["margin_decades"]
                if m is not None:
                    ks.append(lv["crosswind_kt"])
                    ms.append(max(min(m, 10.0), -10.0))
            if ks:
                ax.plot(ks, ms, "o-", label=name)
        ax.axhline(0.0, color="r", lw=1)
        ax.set_xlabel("crosswind level K [kt]")
        ax.set_title(f"step {'1, range +-K' if step == 'average' else '2, fixed at K'} ({step} risk)", fontsize=9)
    axes[0].set_ylabel("margin to Table 6 [decades], clipped to +-10")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def crosswind_report(path: str | Path, results: dict[str, Any]) -> Path:
    cap = results["crosswind_capability_kt"]
    rep = HtmlReport(f"Crosswind capability: {results['recipe']}")
    rep.paragraph(f"Crosswind capability: {'none of the levels flown' if cap is None else f'{cap:g} kt'} "
                  f"({results['runs_per_campaign']} runs per campaign, seed {results['seed']}; the search stops at "
                  "the first level where step 1 or step 2 misses a Table 6 risk, read from Gaussian tails as the "
                  "benchmark reads them).", cls="note")
    gaps = (results.get("protocol") or {}).get("softer_than_benchmark") or []
    rep.paragraph(f"Protocol '{(results.get('protocol') or {}).get('protocol')}'; softer than the benchmark's "
                  "where: " + "; ".join(gaps) + ".", cls="note")
    rows = []
    for lv in results["levels"]:
        for step in ("average", "limit"):
            s = lv[step]
            rows.append([f"{lv['crosswind_kt']:g}", step, "met" if s["met"] else "missed: " + ", ".join(s["missed"]),
                         f"{s['touched_down']}/{s['runs']}", f"{s['wall_s']:.0f}"])
    rep.table(["crosswind kt", "step", "Table 6", "touched down", "wall s"], rows)
    rep.image(figure_png(crosswind_figure(results)), "each risk's margin to Table 6 against the crosswind level")
    return rep.write(path)
