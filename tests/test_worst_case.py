"""The worst-case search (tsdesign.landing.worst_case) on functions with known minima."""

from __future__ import annotations

import numpy as np
import pytest

from tsdesign.landing.worst_case import BOX, search_worst


def test_the_search_finds_the_known_minimum_of_a_bowl_in_the_dispersion_box():
    """f = Σ ((x − c)/w)² − 5 over the 8-D box, c inside it: min −5 at c."""
    lo, hi = np.array([b[0] for b in BOX]), np.array([b[1] for b in BOX])
    c = lo + 0.3 * (hi - lo)
    w = hi - lo

    def bowl(x):
        return np.sum(((x - c) / w) ** 2, axis=1) - 5.0

    res = search_worst(bowl, BOX, budget=8000, seed=1)
    assert res["evaluations"] <= 8000 + 160
    assert res["f"] == pytest.approx(-5.0, abs=1e-3)
    np.testing.assert_allclose((res["x"] - c) / w, 0.0, atol=0.03)


def test_the_search_escapes_local_minima_of_a_rastrigin_function():
    """Rastrigin in 2 D on [−5.12, 5.12]²: global minimum 0 at the origin among 120 local ones."""
    def rastrigin(x):
        return 20.0 + np.sum(x * x - 10.0 * np.cos(2 * np.pi * x), axis=1)

    res = search_worst(rastrigin, [(-5.12, 5.12)] * 2, budget=4000, seed=0)
    assert res["f"] < 1e-3 and np.all(np.abs(res["x"]) < 1e-2)


def test_a_budget_below_two_generations_is_refused():
    with pytest.raises(ValueError, match="--budget must be an integer >= 320"):
        search_worst(lambda x: x[:, 0], BOX, budget=100)


@pytest.mark.slow
def test_tsdesign_worst_case_keeps_cases_the_single_run_runtime_reproduces(tmp_path):
    """`tsdesign worst-case` on the sink rate with the smallest budget: the kept cases are
    distinct, ranked, inside Table 5's box, and each re-flown by the single-run runtime gives the
    sink rate the batched search saw (to 1 %)."""
    import json

    from tsdesign.cli import main

    assert main(["worst-case", "synthesis/a310_autoland.toml", "--requirement", "sink_rate_m_s", "--budget", "320",
                 "--out", str(tmp_path / "wc")]) == 0
    res = json.loads((tmp_path / "wc" / "results.json").read_text())["worst_case"]
    kept = json.loads((tmp_path / "wc" / "worst_cases.json").read_text())["cases"]
    assert res["evaluations"] <= 320 + 160 and len(kept) == 3
    margins = [c["margin"] for c in kept]
    assert margins == sorted(margins) and margins[0] == res["worst_margin"]
    for c in kept:
        for (name, *_), (lo, hi) in zip(__import__("tsdesign.landing.rare", fromlist=["x"]).DIMENSIONS, BOX,
                                        strict=True):
            assert lo <= c[name] <= hi
        assert c["reflown_sink_rate_m_s"] == pytest.approx(res["high"] - c["margin"], rel=0.01)
    assert (tmp_path / "wc" / "report.html").is_file()


def test_the_baselines_worst_landings_are_kept_as_regression_cases():
    """The three worst sink-rate landings a search found for the benchmark's baseline under its protocol
    (tests/regression/, with the command that made them), re-flown by the single-run runtime: each
    still touches down at the sink rate the search saw (to 1 %), its integration converged — a change
    of the aircraft, the protocol or the law that moves them shows here first."""
    import json
    from pathlib import Path

    from tsdesign.autoland import design_autoland
    from tsdesign.landing.flight import fly_landing

    kept = json.loads((Path(__file__).parent / "regression" / "worst_cases_a310_calc_baseline_sink_rate.json")
                      .read_text())
    bundle, _ = design_autoland("a310_calc_baseline", progress=False)
    assert kept["made_by"].startswith("tsdesign worst-case a310_calc_baseline")
    for c in kept["cases"]:
        params = {k: v for k, v in c.items() if not (k == "margin" or k.startswith("reflown_"))}
        out = fly_landing(bundle, params)
        assert out["status"] == c["reflown_status"] == "touched down" and out["converged"]
        assert out["sink_rate_m_s"] == pytest.approx(c["reflown_sink_rate_m_s"], rel=0.01)
