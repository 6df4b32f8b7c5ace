"""The main gear's kinematics and the benchmark's touchdown outputs (tsdesign.landing.gear):
the velocity of eq. (G2) against a finite difference of the position (G1) along the plant's own
state derivative, the height against the plant's ground clearance, the sink rate against the
derivative of that clearance, and HTP60 on trajectories whose answer is known."""

import math

import numpy as np
import pytest

from tsdesign.landing.benchmark import nominal
from tsdesign.landing.flight import flight_model
from tsdesign.landing.gear import HTP60_X_M, benchmark_outputs, gear_kinematics, htp60_m


@pytest.fixture(scope="module", params=["runway", "longitudinal"])
def plant(request):
    return flight_model("a310", nominal(runway_slope=0.01), request.param)


def _trim(plant, gear_height_m):
    """A trim on the -3 deg slope with its state extended by x = 0 where the trim leaves it out."""
    tr = plant.trim(flight_path_angle_rad=math.radians(-3.0), gear_height_m=gear_height_m)
    n = len(plant.state_names)
    return np.concatenate([tr.x, np.zeros(n - tr.x.size)]), tr.u


def _states(plant, k=6, seed=3):
    """States near a trim with random rates and attitudes, and inputs at the trim's."""
    x0, u0 = _trim(plant, 40.0)
    rng = np.random.default_rng(seed)
    names = plant.state_names
    spread = {"u": 3.0, "v": 2.0, "w": 1.0, "p": 0.1, "q": 0.1, "r": 0.1, "phi": 0.2, "theta": 0.1, "psi": 0.2,
              "h": 5.0, "y": 10.0, "x": 100.0}
    X = x0 + rng.standard_normal((k, len(names))) * np.array([spread[n] for n in names])
    return X, u0


def test_gear_velocity_is_the_derivative_of_its_position(plant):
    X, u = _states(plant)
    eps = 1e-4
    for x in X:
        xd = plant.derivatives(0.0, x, u)
        g, gp, gm = (gear_kinematics(plant, x + s * eps * xd) for s in (0.0, 1.0, -1.0))
        for pos, vel in (("x_m", "vx_m_s"), ("y_m", "vy_m_s")):
            assert (gp[pos] - gm[pos]) / (2 * eps) == pytest.approx(float(g[vel]), abs=1e-6)
        # the sink rate relative to the runway is minus the rate of the plant's own gear clearance
        dh = (float(plant.ground_clearance_m(x + eps * xd)) - float(plant.ground_clearance_m(x - eps * xd))) / (2 * eps)
        assert float(g["sink_m_s"]) == pytest.approx(-dh, abs=1e-6)
        assert float(g["height_m"]) == pytest.approx(float(plant.ground_clearance_m(x)), abs=1e-9)


def test_gear_sideslip_is_the_track_to_body_angle():
    plant = flight_model("a310", nominal(), "runway")
    X, _ = _states(plant)
    x = X[0].copy()
    names = plant.state_names
    for k in ("p", "q", "r"):  # no rotation: the gear moves with the c.g.
        x[names.index(k)] = 0.0
    g = gear_kinematics(plant, x)
    u, v, w = (x[names.index(k)] for k in "uvw")
    phi, theta = x[names.index("phi")], x[names.index("theta")]
    # the ground track relative to the body, from the body velocity's horizontal projection
    R = gear_kinematics.__globals__["euler_to_dcm"](phi, theta, 0.0)
    track_body = math.atan2(R[3] * u + R[4] * v + R[5] * w, R[0] * u + R[1] * v + R[2] * w)
    assert float(g["sideslip_rad"]) == pytest.approx(track_body, abs=1e-12)


def _straight(plant, x_start, x_end, height_at, n=200):
    """A wings-level trajectory in the plane of the runway axis whose gear height is height_at(x_g)."""
    x0, _ = _trim(plant, 20.0)
    names = plant.state_names
    X = np.tile(x0, (n, 1))
    X[:, names.index("x")] = np.linspace(x_start, x_end, n)
    g = gear_kinematics(plant, X)
    X[:, names.index("h")] += height_at(g["x_m"]) - g["height_m"]
    return X


def test_htp60_reads_the_height_where_the_gear_passes_60_m(plant):
    X = _straight(plant, -400.0, 300.0, lambda xg: 20.0 - 0.02 * xg)
    td = {k: float(v) for k, v in gear_kinematics(plant, X[-1]).items()}
    assert htp60_m(plant, X, dict(td, x_m=400.0)) == pytest.approx(20.0 - 0.02 * HTP60_X_M, abs=1e-9)


def test_htp60_of_a_touchdown_short_of_60_m_is_the_height_its_path_would_have(plant):
    X = _straight(plant, -300.0, 30.0, lambda xg: 1.0 - 0.05 * xg)
    td = {"x_m": 20.0, "vx_m_s": 70.0, "sink_m_s": 0.7}
    assert htp60_m(plant, X, td) == pytest.approx(-(HTP60_X_M - 20.0) * 0.01)
    out = benchmark_outputs(plant, X, X[-1])
    assert set(out) == {"htp60_m", "xtp_m", "vztp_ft_s", "ytp_m", "phi_deg", "sstp_deg"}
    assert math.isnan(out["ytp_m"]) == ("y" not in plant.state_names)
