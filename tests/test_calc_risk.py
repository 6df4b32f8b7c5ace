"""The benchmark's reading of a campaign (Gaussian tails against Table 6), checked against
sampled tails and exact normal quantiles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from tsdesign.landing.calc_risk import CALC_RISKS, calc_risks, gaussian_tail


def test_a_gaussian_tail_is_the_sampled_fraction_beyond_the_limit():
    rng = np.random.default_rng(5)
    x = rng.normal(1.2, 0.8, 2_000_000)
    for limit, two in ((2.5, False), (2.0, True), (3.0, True)):
        sampled = np.mean(np.abs(x) > limit) if two else np.mean(x > limit)
        assert gaussian_tail(1.2, 0.8, limit, two) == pytest.approx(sampled, rel=0.02)


def test_a_far_tail_does_not_underflow_and_matches_the_normal_quantile():
    """A 6-sigma and a 30-sigma tail: Φ(−6) = 9.87e-10, and 4.9e-198 where 1 − Φ would be 0."""
    assert gaussian_tail(0.0, 1.0, 6.0, False) == pytest.approx(norm.sf(6.0), rel=1e-12)
    assert gaussian_tail(0.0, 1.0, 30.0, False) == pytest.approx(4.906713927148187e-198, rel=1e-9)


def _run(**q):
    base = {"status": "touched down", "htp60_m": 12.0, "xtp_m": 450.0, "vztp_ft_s": 3.3, "ytp_m": 0.0,
            "phi_deg": 0.0, "sstp_deg": 0.0}
    return {**base, **q}


def test_the_risk_table_fits_each_output_and_reads_its_tail_against_table_6():
    """200 runs with sink rates N(5, 2²) ft/s: P(VZTP > 10 ft/s) from the sample's moments, the count
    beside it, the margin in decades against 1e-6; a longitudinal campaign's lateral risks are
    not evaluated."""
    rng = np.random.default_rng(2)
    sinks = rng.normal(5.0, 2.0, 200)
    runs = [_run(vztp_ft_s=float(s), ytp_m=math.nan, phi_deg=math.nan, sstp_deg=math.nan) for s in sinks]
    rows = {r["risk"]: r for r in calc_risks(runs)}
    assert [r["risk"] for r in calc_risks(runs)] == [c.risk for c in CALC_RISKS]
    hard = rows["hard landing (average)"]
    mu, sd = float(np.mean(sinks)), float(np.std(sinks, ddof=1))
    assert hard["mean"] == pytest.approx(mu) and hard["std"] == pytest.approx(sd)
    p = norm.sf((10.0 - mu) / sd)
    assert hard["p_gaussian"] == pytest.approx(p, rel=1e-9)
    assert hard["margin_decades"] == pytest.approx(-6 - math.log10(p), rel=1e-9)
    assert hard["violations"] == int(np.sum(sinks > 10.0)) and hard["runs"] == 200
    assert rows["hard landing (limit)"]["threshold_limit"] == 1e-5 and rows["steep bank"]["threshold_average"] == 1e-8
    assert rows["decentred landing"]["p_gaussian"] is None and "not evaluated" in rows["decentred landing"]["note"]
    assert rows["short landing"]["mean"] == pytest.approx(12.0)


def test_a_short_landing_is_the_lower_tail_of_htp60():
    """HTP60 < 0 reads the lower tail: N(8, 3²) m over 300 runs gives Φ(−μ/σ) of the sample's moments."""
    rng = np.random.default_rng(4)
    h = rng.normal(8.0, 3.0, 300)
    short = next(r for r in calc_risks([_run(htp60_m=float(v)) for v in h]) if r["risk"] == "short landing")
    mu, sd = float(np.mean(h)), float(np.std(h, ddof=1))
    assert short["p_gaussian"] == pytest.approx(norm.cdf(-mu / sd), rel=1e-9)
    assert short["violations"] == int(np.sum(h < 0.0))


def test_a_run_that_did_not_touch_down_is_a_violation_and_withholds_the_gaussian_reading():
    runs = [_run(vztp_ft_s=3.0 + 0.03 * i) for i in range(150)] + [{"status": "left the envelope"}]
    hard = next(r for r in calc_risks(runs) if r["risk"] == "hard landing (average)")
    assert hard["violations"] == 1 and hard["runs"] == 151 and hard["p_gaussian"] is None
    assert "did not touch down" in hard["note"]


def test_a_limit_campaign_reads_its_margins_against_the_limit_thresholds():
    runs = [_run(vztp_ft_s=3.0 + 0.03 * (i % 50), ytp_m=1.5 * ((i % 9) - 4)) for i in range(200)]
    avg = {r["risk"]: r for r in calc_risks(runs)}
    lim = {r["risk"]: r for r in calc_risks(runs, step="limit")}
    p = lim["decentred landing"]["p_gaussian"]
    assert lim["decentred landing"]["margin_decades"] == pytest.approx(math.log10(1e-5) - math.log10(p))
    assert avg["decentred landing"]["margin_decades"] == pytest.approx(math.log10(1e-6) - math.log10(p))
    assert lim["hard landing (average)"]["margin_decades"] is None  # no limit risk for VZ > 10 ft/s
    assert "no limit risk" in lim["hard landing (average)"]["note"]
    with pytest.raises(ValueError, match="step must be"):
        calc_risks(runs, step="both")


def test_a_limit_fixes_one_parameter_in_every_run_and_keeps_the_other_draws():
    from tsdesign.landing.benchmark import KT_M_S, approach_speed_m_s, draw_runs

    free = draw_runs(50, 4, dispersions="calc")
    fixed = draw_runs(50, 4, dispersions="calc", limits={"crosswind_kt": 20.0, "mass_t": 180.0})
    for a, b in zip(free, fixed, strict=True):
        assert b["crosswind_m_s"] == pytest.approx(20 * KT_M_S) and b["mass_kg"] == 180e3
        assert b["headwind_m_s"] == a["headwind_m_s"] and b["runway_elevation_m"] == a["runway_elevation_m"]
        assert b["approach_speed_m_s"] == pytest.approx(approach_speed_m_s(180e3, a["headwind_m_s"]))
    with pytest.raises(ValueError, match="not one of"):
        draw_runs(1, 0, limits={"crosswind": 20.0})
    with pytest.raises(ValueError, match=r"must be a number in \[-60, 60\]"):
        draw_runs(1, 0, limits={"crosswind_kt": 99.0})


def test_the_tail_diagnostics_flag_a_heavy_tail_and_pass_a_gaussian_one():
    """A Gaussian sample: normality not rejected, about the expected count beyond 2.5 sigma; a
    lognormal one (skewed, the heavy side toward a long landing): rejected, skewed, several times
    the Gaussian's count beyond 2.5 sigma on the event's side; a lower-tail event counts its own side."""
    from tsdesign.landing.calc_risk import CALC_RISKS, tail_diagnostics

    long_landing = next(c for c in CALC_RISKS if c.quantity == "xtp_m")
    short = next(c for c in CALC_RISKS if c.quantity == "htp60_m")
    rng = np.random.default_rng(4)
    g = tail_diagnostics(rng.normal(300.0, 100.0, 20000), long_landing)
    assert g["normality_p"] > 1e-3 and abs(g["skewness"]) < 0.1
    assert abs(g["observed_beyond"] - g["expected_beyond"]) < 4 * math.sqrt(g["expected_beyond"])
    h = tail_diagnostics(np.exp(rng.normal(5.5, 0.4, 20000)), long_landing)
    assert h["normality_p"] < 1e-6 and h["skewness"] > 0.5 and h["observed_beyond"] > 3 * h["expected_beyond"]
    lower = tail_diagnostics(-np.exp(rng.normal(1.0, 0.4, 20000)), short)  # the heavy side is the low one
    assert lower["observed_beyond"] > 3 * lower["expected_beyond"]
    assert tail_diagnostics(np.ones(50), long_landing)["normality_p"] is None
