"""The sloped runway (CALC's runway-slope dispersion): the plant's gear height and ground
effect count from the runway surface, the glide path passes the touchdown height over the
aiming point on it, and the flare meets the path's rate relative to the runway."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tsdesign.aircraft.a310 import A310Model
from tsdesign.aircraft.a310_longitudinal import A310Approach
from tsdesign.aircraft.a310_runway import A310RunwayApproach
from tsdesign.landing.guidance import GlidePath


def _sloped(model: A310Model, s: float) -> A310Model:
    return A310Model(dataclasses.replace(model.params, runway_slope=s), attitude=model.attitude,
                     aero_axes=model.aero_axes)


@pytest.mark.parametrize("plant_type", [A310RunwayApproach, A310Approach])
def test_on_a_sloped_runway_the_aircraft_flies_as_over_a_flat_one_at_the_same_gear_height(euler_model, rng,
                                                                                          plant_type):
    """With slope s the gear height drops by s times the gear's x, and the derivatives equal the
    flat runway's at the state raised by that drop (only the ground effect reads the height)."""
    s = 0.012
    flat, sloped = plant_type(euler_model), plant_type(_sloped(euler_model, s))
    n = len(flat.state_names)
    X = np.zeros((20, n))
    names = list(flat.state_names)
    X[:, names.index("u")] = rng.uniform(60, 75, 20)
    X[:, names.index("w")] = rng.uniform(2, 8, 20)
    X[:, names.index("theta")] = rng.uniform(-0.05, 0.12, 20)
    X[:, names.index("h")] = rng.uniform(4, 30, 20)
    X[:, names.index("x")] = rng.uniform(-600, 900, 20)
    if "phi" in names:
        X[:, names.index("phi")] = rng.uniform(-0.1, 0.1, 20)
        X[:, names.index("v")] = rng.uniform(-3, 3, 20)
    U = np.tile([1.1, 0.0, -0.4, 0.0], (20, 1)) if n > 6 else np.tile([1.1, -0.4], (20, 1))
    drop = flat.ground_clearance_m(X) - sloped.ground_clearance_m(X)
    theta = X[:, names.index("theta")]
    x_gear = X[:, names.index("x")] + np.cos(theta) * euler_model.params.gear_x_m \
        + np.sin(theta) * np.cos(X[:, names.index("phi")] if "phi" in names else 0.0) * euler_model.params.gear_z_m
    np.testing.assert_allclose(drop, s * x_gear, rtol=1e-9, atol=1e-9)
    raised = X.copy()
    raised[:, names.index("h")] -= drop
    np.testing.assert_allclose(flat.ground_clearance_m(raised), sloped.ground_clearance_m(X), atol=1e-9)
    np.testing.assert_allclose(sloped.derivatives(0.0, X, U), flat.derivatives(0.0, raised, U), rtol=1e-10,
                               atol=1e-10)
    assert not np.allclose(sloped.derivatives(0.0, X, U), flat.derivatives(0.0, X, U))  # the ground effect


def test_the_glide_path_and_flare_count_from_the_sloped_runway():
    s, gam, vg = 0.008, math.radians(3.0), 66.0
    g = GlidePath(u_approach_m_s=66.0, glide_slope_rad=-gam, aim_point_m=300.0, touchdown_cg_height_m=5.8,
                  lead_s=5.0, flare_height_m=12.0, touchdown_sink_m_s=0.6, runway_slope=s)
    assert g.path_height(300.0) == pytest.approx(5.8 + 300.0 * s)  # over the aiming point, on the runway
    assert g.path_height(0.0) - g.path_height(100.0) == pytest.approx(100.0 * math.tan(gam))
    tau = g.flare_time_constant(vg)
    # at the flare entry (12 m above the runway below) the commanded rate is the glide path's, -V_g tan(gamma)
    x = 250.0
    h = 5.8 + s * x + 12.0
    rate = (g.height_reference(0.0, h, x, vg) - h) / 5.0
    assert rate == pytest.approx(-vg * math.tan(gam), rel=1e-12)
    # at touchdown height over the runway below: the target sink rate relative to the rising runway
    h = 5.8 + s * x
    assert (g.height_reference(0.0, h, x, vg) - h) / 5.0 == pytest.approx(s * vg - 0.6)
    assert tau == pytest.approx(12.0 / (vg * (math.tan(gam) + s) - 0.6))


def test_outside_fraction_counts_the_samples_with_a_premise_beyond_the_box():
    """outside_fraction: the share of samples with any premise state beyond its box (the
    TS model's small slack included), read from the plant's own state layout."""
    from types import SimpleNamespace

    from tsdesign.landing.flight import outside_fraction
    from tsdesign.polytope import GridWeights, TSModel

    ts = TSModel(np.zeros((4, 2, 2)), np.zeros((4, 2, 1)),
                 [GridWeights(s, np.array([-1.0, 1.0]), np.eye(2)) for s in ("u", "h")], ("u", "h"), ("de",),
                 premise_states=("u", "h"))
    plant = SimpleNamespace(state_names=("h", "q", "u"))  # another order than the TS model's
    x = np.array([[0.0, 9.0, 0.5],    # inside
                  [2.0, 0.0, 0.0],    # h beyond
                  [0.0, 0.0, -3.0],   # u beyond
                  [0.99, 5.0, -0.99]])
    assert outside_fraction(ts, plant, x) == pytest.approx(0.5)
    assert outside_fraction(ts, SimpleNamespace(state_names=("h", "q")), x[:, :2]) is None
