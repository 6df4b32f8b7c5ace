"""Trim as CALC defines it (docs/a310_benchmark.md)."""

import math

import numpy as np
import pytest

from tsdesign import TrimError

RESIDUAL = 1e-9  # the contract of the issue


@pytest.mark.parametrize("attitude", ["quaternion", "euler"])
@pytest.mark.parametrize("gamma_deg", [0.0, -3.0, 2.0])
def test_trim_is_an_equilibrium(a310, attitude, gamma_deg):
    model = a310.model(attitude=attitude)
    tr = model.trim(flight_path_angle_rad=math.radians(gamma_deg))
    assert tr.residual <= RESIDUAL
    f = model.derivatives(0.0, tr.x, tr.u)
    assert np.max(np.abs(f[: model.n_states - 3])) <= RESIDUAL
    va = tr.info["airspeed_m_s"]
    # flight path: z' = -V_a sin(gamma) with no wind; x' = V_a cos(gamma)
    assert f[-1] == pytest.approx(-va * math.sin(math.radians(gamma_deg)), abs=1e-9)
    assert f[-3] == pytest.approx(va * math.cos(math.radians(gamma_deg)), rel=1e-12)
    assert tr.info["gear_height_m"] == pytest.approx(500.0, abs=1e-9)
    assert tr.info["theta_rad"] - tr.info["alpha_rad"] == pytest.approx(math.radians(gamma_deg), abs=1e-14)


def test_default_trim_is_the_paper_validation_trim(a310, level_trim):
    d = level_trim.as_dict()
    # V_c = 2.572 + 0.5144 max(119 sqrt(150/140), 118) = 65.934 m/s; V_c = sqrt(rho/1.2257) V_a
    assert d["calibrated_airspeed_m_s"] == pytest.approx(65.934, abs=5e-4)
    assert d["airspeed_m_s"] == pytest.approx(65.934 / math.sqrt(a310.params.density_kg_m3 / 1.2257), rel=1e-4)
    assert d["v"] == d["p"] == d["q"] == d["r"] == d["da"] == d["dr"] == 0.0
    assert 0.95 <= d["epr"] <= 1.6
    assert math.hypot(d["u"], d["w"]) == pytest.approx(d["airspeed_m_s"], rel=1e-14)
    assert level_trim.u.shape == (4,) and level_trim.x.shape == (13,)


def test_quaternion_and_euler_trims_agree(a310, level_trim):
    te = a310.model(attitude="euler").trim()
    np.testing.assert_allclose(te.u, level_trim.u, atol=1e-12)
    assert te.as_dict()["theta"] == pytest.approx(level_trim.info["theta_rad"], abs=1e-12)


def test_trim_by_altitude_and_by_true_airspeed(quat_model):
    tr = quat_model.trim(airspeed_m_s=80.0, altitude_m=300.0)
    assert tr.residual <= RESIDUAL
    assert tr.info["airspeed_m_s"] == 80.0
    assert tr.x[12] == -300.0
    slow = quat_model.trim(airspeed_m_s=70.0, altitude_m=300.0)
    assert slow.info["alpha_rad"] > tr.info["alpha_rad"]  # slower needs more lift coefficient


def test_trim_in_a_steady_wind_keeps_the_air_relative_solution(quat_model):
    calm = quat_model.trim()
    windy = quat_model.trim(wind_ned_m_s=(-12.0, 4.0, 0.5))
    assert windy.residual <= RESIDUAL
    np.testing.assert_allclose(windy.u, calm.u, atol=1e-12)
    f = quat_model.derivatives(0.0, windy.x, windy.u, np.array([-12.0, 4.0, 0.5]))
    assert f[10] == pytest.approx(calm.info["airspeed_m_s"] - 12.0, rel=1e-10)  # ground speed, headwind
    assert f[11] == pytest.approx(4.0, rel=1e-10)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(airspeed_m_s=70.0, calibrated_airspeed_m_s=70.0), "not both"),
        (dict(gear_height_m=10.0, altitude_m=10.0), "not both"),
        (dict(airspeed_m_s=-1.0), r"airspeed must be in \(0, 500\] m/s, got -1"),
        (dict(flight_path_angle_rad=1.0), r"within \+-30 deg"),
        (dict(gear_height_m=-5.0), "gear_height_m must be >= 0, got -5"),
        (dict(wind_ned_m_s=(1.0, 2.0)), "wind_ned_m_s must be three finite numbers"),
    ],
)
def test_bad_trim_requests_are_rejected(quat_model, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        quat_model.trim(**kwargs)


def test_an_unreachable_trim_raises_trim_error(quat_model):
    with pytest.raises(TrimError):
        quat_model.trim(airspeed_m_s=20.0)  # far below the stall: no equilibrium
