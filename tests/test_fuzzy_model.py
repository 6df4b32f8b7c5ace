"""The exact fuzzy A310 (Tables 1-13): agreement, rules and validity box."""

import math

import numpy as np
import pytest

import tsdesign
from tsdesign import OutOfValidityDomain
from tsdesign.sim import Pulses
from tsdesign.validation import random_states_in_bounds

DERIV_REL = 1e-10  # the contract: fuzzy and nonlinear derivatives agree to round-off


@pytest.mark.parametrize("sector", ["constant", "tangent-chord"])
def test_fuzzy_derivatives_equal_the_nonlinear_ones_inside_the_bounds(a310, quat_model, sector):
    fz = tsdesign.fuzzy_model(a310, ground_effect_sector=sector)
    x, u = random_states_in_bounds(fz, 4000, seed=7)
    f_nl = quat_model.derivatives(0.0, x, u)
    f_fz = fz.derivatives(0.0, x, u)
    # relative to |f_i| + the component's median magnitude: w' near trim is a small difference
    # of ~200 m/s^2 force terms, so |f_i| alone would judge round-off against a cancellation
    scale = np.abs(f_nl) + np.median(np.abs(f_nl), axis=0)
    np.testing.assert_array_equal(f_fz[:, 6:], f_nl[:, 6:])  # kinematics: the same polynomials
    assert np.max(np.abs(f_fz - f_nl) / scale) <= DERIV_REL


def test_fuzzy_wind_axes_variant_matches_too(a310, rng):
    fz = tsdesign.fuzzy_model(a310, aero_axes="wind")
    nl = a310.model(aero_axes="wind")
    x, u = random_states_in_bounds(fz, 500, seed=3)
    np.testing.assert_allclose(fz.derivatives(0, x, u), nl.derivatives(0, x, u), rtol=1e-10, atol=1e-12)


def test_fuzzy_model_has_the_nonlinear_interface(fuzzy, quat_model, level_trim):
    assert fuzzy.state_names == quat_model.state_names
    assert fuzzy.input_names == ("epr", "da", "de", "dr")
    tr = fuzzy.trim()
    assert tr.residual <= 1e-9
    np.testing.assert_allclose(tr.u, level_trim.u, atol=1e-12)
    A_f, B_f = fuzzy.linearize(tr.x, tr.u)
    A_n, B_n = quat_model.linearize(tr.x, tr.u)
    np.testing.assert_allclose(A_f, A_n, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(B_f, B_n, rtol=1e-6, atol=1e-9)


def test_rules_show_every_table_and_reproduce_each_term(fuzzy, level_trim):
    x = level_trim.x.copy()
    x[1], x[3], x[4], x[5] = 2.0, 0.05, -0.02, 0.03
    rules = fuzzy.rules(x)
    tables = [r["table"] for r in rules]
    assert tables == [f"Table {k}" for k in range(1, 14)]
    for r in rules:
        weights = [rule["weight"] for rule in r["rules"]]
        assert sum(weights) == pytest.approx(1.0, abs=1e-12)
        assert all(-1e-12 <= w <= 1 + 1e-12 for w in weights)
        assert r["value"] == pytest.approx(r["exact"], rel=1e-12, abs=1e-15), r["name"]
    alpha = rules[0]
    assert [rule["consequent"] for rule in alpha["rules"]] == [40.0, -40.0, 0.0, 0.0]  # Table 1
    beta = rules[1]
    assert [rule["consequent"] for rule in beta["rules"]] == pytest.approx([math.pi / 2, -math.pi / 2, 1, -1])
    text = fuzzy.format_rules(x)
    assert "C_n3 (Table 13)" in text and "rule 4: IF beta is N2 and alpha is J2" in text


def _with(x, **changes):
    x = x.copy()
    for k, v in changes.items():
        x[int(k[1:])] = v
    return x


@pytest.mark.parametrize(
    "changes, variable",
    [
        (dict(i4=80.0), "q/Va"),  # q/V_a > 1 rad/m
        (dict(i0=-5.0), "Vax"),  # flying backwards: alpha beyond +-90 deg
        (dict(i12=30.0), "H_LG"),  # gear below the runway
        (dict(i12=-9000.0), "H_LG"),  # above the 8000 m box of the file
        (dict(i0=0.01, i2=2.0), "Vaz/Vax"),
    ],
)
def test_states_outside_the_bounds_raise_naming_the_variable(fuzzy, level_trim, changes, variable):
    x = _with(level_trim.x, **changes)
    with pytest.raises(OutOfValidityDomain, match=rf"^{variable} = .* is outside its validity domain \[") as info:
        fuzzy.derivatives(0.0, x, level_trim.u)
    assert info.value.variable == variable
    lo, hi = info.value.bounds
    assert not lo <= info.value.value <= hi


def test_batch_out_of_bounds_reports_the_worst_value(fuzzy, level_trim):
    x = np.repeat(level_trim.x[None], 3, axis=0)
    x[1, 4], x[2, 4] = 70.0, 90.0
    with pytest.raises(OutOfValidityDomain) as info:
        fuzzy.derivatives(0.0, x, np.repeat(level_trim.u[None], 3, axis=0))
    assert info.value.variable == "q/Va" and info.value.value == pytest.approx(90.0 / np.linalg.norm(x[2, :3]))


def test_leaving_the_box_in_simulation_is_an_event(a310):
    tight = tsdesign.load_aircraft("a310", overrides={"fuzzy_bounds.gear_height_m": [0.0, 505.0]})
    fz = tsdesign.fuzzy_model(tight)
    tr = fz.trim(gear_height_m=500.0)
    climb = Pulses(tr.u, [("epr", 0.0, 30.0, 0.4)], fz.input_names)
    res = tsdesign.simulate(fz, tr.x, 30.0, dt=0.05, inputs=climb, actuators=True)
    assert [e.kind for e in res.events] == ["out_of_validity_domain"]
    ev = res.events[0]
    assert ev.data["variable"] == "H_LG" and ev.data["bounds"] == (0.0, 505.0)
    # the run ends at the first state outside the box, at the event time
    assert ev.t == res.t[-1] < 30.0
    h = fz.gear_height_m(res.x)
    assert h[-1] > 505.0 and np.all(h[:-1] <= 505.0)


def test_fuzzy_model_of_a_non_fixed_wing_plant_is_refused():
    class Fake:
        params = object()
        plant = "f16"

    with pytest.raises(TypeError, match="needs a fixed-wing 6-DOF plant"):
        tsdesign.fuzzy_model(Fake())
