"""The comparison's claim against gain scheduling (README, "Against gain scheduling"),
flown end to end: in its own file so that the parallel test run can give it a worker."""

from __future__ import annotations

import pytest


@pytest.mark.slow
def test_the_constrained_t1q_variant_is_no_worse_than_gain_scheduling_across_the_box(tmp_path):
    """README ("Against gain scheduling"): across the box, the comparison recipe's
    T1-Q variant (poles within 8 rad/s, V 2.5, h 3, throttle 3) has peak speed and
    altitude errors and a time on a limit no larger than gain scheduling's, both
    flown with a converged integration (the recipe's own settings)."""
    import json

    from tsdesign.cli import main
    from tsdesign.recipe import load_recipe

    variant = "T1-Q, poles within 8 rad/s, V 2.5, h 3, throttle 3"
    text = load_recipe("f16_gs_vs_pdc").path.read_text()
    head, rest = text.split("\n[[manoeuvres]]", 1)
    mans = ["[[manoeuvres]]" + m for m in ("\n" + rest.split("\n[baselines]", 1)[0]).split("\n[[manoeuvres]]")[1:]]
    box = next(m for m in mans if "across the box" in m)
    base = "\n[baselines]" + rest.split("\n[baselines]", 1)[1].split("\n[[baselines.variants]]", 1)[0]
    base = base.replace('conditions = ["T1-phi", "nonPDC-phi", "quadratic"]', "conditions = []")
    base = base.replace("vertex_blend = true", "vertex_blend = false")
    mine = next(v for v in text.split("\n[[baselines.variants]]")[1:] if variant in v).split("\n[report]")[0]
    recipe = tmp_path / "box.toml"
    recipe.write_text(head + "\n" + box + "\n" + base + "\n[[baselines.variants]]" + mine
                      + "\n[report]" + text.split("\n[report]", 1)[1])
    assert main(["compare", str(recipe), "--out", str(tmp_path / "out")]) == 0
    res = json.loads((tmp_path / "out" / "results.json").read_text())
    runs = res["manoeuvres"]["speed and altitude across the box"]
    assert set(runs) == {"PDC T1-Q", "gain scheduling", variant}
    gs, t1q = runs["gain scheduling"], runs[variant]
    for m in (gs, t1q):
        assert m["status"] == "flown" and m["integration"]["converged"], m["message"]
    for ch in ("V", "h"):
        assert t1q["channels"][ch]["peak_error"] <= gs["channels"][ch]["peak_error"], ch
    assert t1q["saturated_fraction"] <= gs["saturated_fraction"]
    assert res["baselines"][variant]["constraints"]["pole_region"]["max_radius_rad_s"] == 8.0
