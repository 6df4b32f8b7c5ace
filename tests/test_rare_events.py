"""Rare-event estimators (tsdesign.landing.risk.subset_simulation, importance_sampling) on limit
states with known answers: a linear one in 10 standard-normal dimensions at 1e-6, a series
system of two (exact), a parabola (integrated numerically)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.stats import norm

from tsdesign.landing.risk import design_point, importance_sampling, subset_simulation

BETA = -norm.ppf(1e-6)  # 4.753: P(u·a > β) = 1e-6 for a unit vector a
A = np.ones(10) / math.sqrt(10.0)


def linear(u):
    return BETA - u @ A


def test_subset_simulation_finds_1e6_in_10_dimensions_within_a_factor_2_and_covers_it():
    """20 seeds, 1500 samples per level (at most 10⁴ evaluations): within a factor 2 of 1e-6 in
    at least 18, the reported 95 % interval covering 1e-6 in at least 17."""
    runs = [subset_simulation(linear, 10, n_per_level=1500, p0=0.1, seed=s) for s in range(20)]
    assert max(r.n_evaluations for r in runs) <= 10_000
    assert sum(0.5 <= r.p / 1e-6 <= 2.0 for r in runs) >= 18
    assert sum(r.interval_95[0] <= 1e-6 <= r.interval_95[1] for r in runs) >= 17
    r = runs[0]
    assert len(r.levels) >= 5 and r.levels[-1]["final"] and all(0.2 < lev["acceptance"] < 0.7
                                                                for lev in r.levels[:-1])
    thresholds = [lev["threshold"] for lev in r.levels]
    assert thresholds == sorted(thresholds, reverse=True) and thresholds[-1] == 0.0


def test_subset_simulation_of_a_series_system_matches_its_exact_probability():
    """Failure if either of two orthogonal linear limit states fails: P = 1 − (1 − p1)(1 − p2)."""
    p1, p2 = norm.sf(3.5), norm.sf(4.0)
    exact = 1 - (1 - p1) * (1 - p2)

    def series(u):
        return np.minimum(3.5 - u[:, 0], 4.0 - u[:, 3])

    est = [subset_simulation(series, 10, n_per_level=1000, seed=s).p for s in range(10)]
    assert np.median(est) == pytest.approx(exact, rel=0.3)
    assert sum(0.5 <= p / exact <= 2.0 for p in est) >= 9


def test_subset_simulation_of_a_parabola_matches_its_integral():
    """Failure where u₁ ≥ 3.5 + 0.2 u₂²: P = ∫ φ(u₂) Φ(−3.5 − 0.2 u₂²) du₂."""
    exact = quad(lambda x: norm.pdf(x) * norm.sf(3.5 + 0.2 * x * x), -12, 12, epsabs=1e-16)[0]

    def parabola(u):
        return 3.5 + 0.2 * u[:, 1] ** 2 - u[:, 0]

    est = [subset_simulation(parabola, 4, n_per_level=1000, seed=s).p for s in range(10)]
    assert np.median(est) == pytest.approx(exact, rel=0.3)


def test_importance_sampling_at_the_design_point_subset_simulation_found():
    """The design point of a subset run (the nearest failed sample, ≈ β a) centres a proposal
    that estimates 1e-6 with 2000 evaluations within 30 % in every one of 10 seeds."""
    dp = design_point(subset_simulation(linear, 10, n_per_level=1000, seed=0))
    assert np.linalg.norm(dp) == pytest.approx(BETA, rel=0.15)
    est = [importance_sampling(linear, 10, n=2000, shift=dp, seed=s) for s in range(10)]
    assert all(0.7 <= e.p / 1e-6 <= 1.3 for e in est)
    assert sum(e.interval_95[0] <= 1e-6 <= e.interval_95[1] for e in est) >= 9


@pytest.mark.parametrize("kwargs, fragment", [
    ({"n_per_level": 5}, "n_per_level = 5"),
    ({"p0": 0.7}, "p0 = 0.7"),
    ({"n_per_level": 1005, "p0": 0.1}, "whole divisor"),
])
def test_bad_settings_are_named(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        subset_simulation(linear, 10, **kwargs)
    with pytest.raises(ValueError, match="must map"):
        subset_simulation(lambda u: np.zeros(3), 10, n_per_level=100)


@pytest.mark.slow
def test_on_landings_subset_simulation_agrees_with_a_direct_campaign_at_1e_2():
    """The 6-DOF autoland, its gear sink-rate risk (VZTP, ft/s) tightened to the 98.5th percentile of a
    direct campaign of 300 landings over the same dispersions (the same disturbance seed held):
    subset simulation's estimate lies inside that campaign's 95 % Clopper-Pearson interval."""
    from dataclasses import replace

    from tsdesign.autoland import design_autoland
    from tsdesign.landing.calc_risk import CALC_RISKS
    from tsdesign.landing.flight import fly_landings
    from tsdesign.landing.rare import params_from_normal
    from tsdesign.landing.risk import clopper_pearson

    bundle, _ = design_autoland("synthesis/a310_autoland.toml")
    u = np.random.default_rng(11).standard_normal((300, 8))
    direct = fly_landings(bundle, params_from_normal(u))
    sinks = np.array([r["vztp_ft_s"] if r["status"] == "touched down" else np.inf for r in direct])
    limit = float(np.quantile(sinks, 0.985))
    k = int(np.sum(sinks > limit))
    lo, hi = clopper_pearson(k, len(sinks))
    risk = replace(next(c for c in CALC_RISKS if c.risk == "hard landing (average)"), limit=limit)
    from tsdesign.landing.rare import limit_state

    est = subset_simulation(limit_state(bundle, risk), 8, n_per_level=200, p0=0.1, seed=3, max_levels=3)
    assert lo <= est.p <= hi, (est.p, (lo, hi), k)


def test_the_protocols_normal_space_is_the_benchmarks_draws():
    """Under the benchmark's protocol the standard-normal map gives draw_calc's laws: every
    dispersed parameter's marginal against 4000 protocol draws (two-sample Kolmogorov-Smirnov),
    the clipping's atoms at the same bounds, the derived start and approach speed the same rule;
    a limit fixes its parameter; the worst-case box is the laws' ranges."""
    from scipy.stats import ks_2samp

    from tsdesign.landing.benchmark import approach_speed_m_s, draw_runs
    from tsdesign.landing.rare import CALC_DIMENSIONS, DispersionSpace

    space = DispersionSpace("calc")
    assert space.dim == len(CALC_DIMENSIONS) == 9
    u = np.random.default_rng(5).standard_normal((4000, space.dim))
    mapped = space.from_normal(u)
    drawn = draw_runs(4000, 3, dispersions="calc")
    for name in (*space.names, "runway_temperature_degC", "approach_speed_m_s"):
        a = np.array([r[name] for r in mapped])
        b = np.array([r[name] for r in drawn])
        assert ks_2samp(a, b).pvalue > 1e-3, name
        assert a.min() >= b.min() - 0.05 * (b.max() - b.min()) and a.max() <= b.max() + 0.05 * (b.max() - b.min())
    head = np.array([r["headwind_m_s"] for r in mapped])
    assert np.isclose(head.max(), 30.0 * 1852 / 3600)  # the clipping's atom, as the draws have it
    for r in mapped[:50]:
        assert r["beam_offset_m"] == -30.0 and r["lateral_offset_m"] == 20.0
        assert r["approach_speed_m_s"] == approach_speed_m_s(r["mass_kg"], r["headwind_m_s"])
    fixed = DispersionSpace("calc", limits={"crosswind_kt": 20.0}).from_normal(u[:20])
    assert all(r["crosswind_m_s"] == pytest.approx(20.0 * 1852 / 3600) for r in fixed)
    wide = DispersionSpace("calc", crosswind_max_kt=30.0)
    assert wide.box[space.names.index("crosswind_m_s")][1] == pytest.approx(30.0 * 1852 / 3600)
    assert space.box[space.names.index("runway_elevation_m")] == pytest.approx((-1000 * 0.3048, 9200 * 0.3048))
    x = np.array([[np.mean(b) for b in space.box]])
    assert space.from_box(x)[0]["mass_kg"] == pytest.approx(150e3)
