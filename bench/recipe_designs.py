"""Every recipe's design on this machine (target: each <= 20 s on 2 cores).

For each recipe in synthesis/ with an [lmi] section: its TS polytope (``polytope_s``: the
trims, the samples and the transformation, with the actuators' lags where the recipe asks
for them), then its synthesis as ``tsdesign design`` runs it (``synthesis_s``: every
solve of the μ, level and anchor searches and the verification), γ, the LMI count, the
solves (the searches' trials) and, for a recipe with input bounds, the level used and
whether it was searched.  ``design_s`` = polytope_s + synthesis_s is what the target reads.

Prints JSON and writes the record bench/results/recipe_designs.json
(docs/results/recipe_designs.md), with the machine load before and after: the machine is
shared, so a recipe's time is comparable with another's in the same record, not across records.
``--only NAME[,NAME]`` designs those recipes alone (the record then says so in its name).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from records import emit, load_now

from tsdesign.recipe import load_recipe
from tsdesign.stages import design_polytope, synthesize_recipe

TARGET_S = 20.0
SYNTHESIS = Path(__file__).resolve().parent.parent / "synthesis"


def design_row(path: Path) -> dict[str, object]:
    """One recipe designed, timed."""
    recipe = load_recipe(path)
    t0 = time.perf_counter()
    step = design_polytope(recipe, progress=False)
    t1 = time.perf_counter()
    _, aug, design = synthesize_recipe(recipe, step, progress=False)
    t2 = time.perf_counter()
    ib = design.constraints.get("input_bounds") or {}
    return {"recipe": path.stem, "condition": design.condition, "status": design.status.value,
            "gamma": round(float(design.gamma), 4), "rules": design.r, "lmis": design.n_lmis,
            "solves": max(1, len(design.mu_search)), "level": ib.get("level"),
            "level_searched": ib.get("level_searched"), "covered_corners": len(step.covered),
            "polytope_s": round(t1 - t0, 1), "synthesis_s": round(t2 - t1, 1), "design_s": round(t2 - t0, 1),
            "within_target": (t2 - t0) <= TARGET_S}


def main() -> None:
    only = None
    if "--only" in sys.argv:
        k = sys.argv.index("--only")
        if k + 1 >= len(sys.argv):
            print("--only: give recipe names separated by commas, e.g. --only a310_autoland_ils", file=sys.stderr)
            sys.exit(2)
        only = sys.argv[k + 1].split(",")
        unknown = [n for n in only if not (SYNTHESIS / f"{n}.toml").is_file()]
        if unknown:
            known = sorted(p.stem for p in SYNTHESIS.glob("*.toml"))
            print(f"--only: no recipe {unknown} in synthesis/ (it has {known})", file=sys.stderr)
            sys.exit(2)
    load0 = load_now()
    rows = []
    for path in sorted(SYNTHESIS.glob("*.toml")):
        if only is not None and path.stem not in only:
            continue
        if load_recipe(path).lmi is None:
            continue  # no LMI design (the benchmark's classical baseline)
        rows.append(design_row(path))
        print(rows[-1], file=sys.stderr, flush=True)
    figures = {"target": f"every recipe's design <= {TARGET_S:g} s on 2 cores", "recipes": rows,
               "within_target": sum(bool(r["within_target"]) for r in rows), "of": len(rows)}
    emit("recipe_designs" + ("_only_" + "_".join(only) if only else ""), figures, load_before=load0)


if __name__ == "__main__":
    main()
