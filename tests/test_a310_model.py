"""Each term of [B24] eqs. (2)-(18) against an independent computation."""

import math

import numpy as np
import pytest
from conftest import random_euler_states, random_inputs
from scipy.spatial.transform import Rotation

import tsdesign
from tsdesign import OutOfValidityDomain
from tsdesign.aircraft.rotations import euler_to_quat

REL = 1e-11  # relative agreement of two double-precision evaluations of the same equations


def _quat_state(euler_model, xe):
    return euler_model.convert_state(xe, "quaternion")


def _coefficients_eq14_15(a, alpha, beta, va, p, q, r, h, da, de, dr, cbar):
    """Independent transcription of eqs. (14)-(15) (CALC eq. 27 corrected)."""
    CL = a.CL0 + a.CL_alpha * alpha + cbar / va * a.CL_q * q + a.CL_de * de + a.CL_H * math.exp(-a.lambda_L_per_m * h)
    CY = a.CY_beta * beta + a.CY_dr * dr
    CD = a.CD0 + a.CD_alpha * alpha + a.CD_alpha2 * alpha**2
    k = cbar / va
    Cl = a.Cl_beta * beta + k * (a.Cl_p * p + (a.Cl_r0 + a.Cl_r_alpha * alpha) * r) + a.Cl_da * da + a.Cl_dr * dr
    Cm = (a.Cm0 + a.Cm_alpha * alpha + cbar / va * a.Cm_q * q + a.Cm_de * de
          + (a.Cm_H0 + a.Cm_H_alpha * alpha) * math.exp(-a.lambda_m_per_m * h))
    Cn = ((a.Cn_beta0 + a.Cn_beta_alpha * alpha) * beta + k * (a.Cn_r * r + (a.Cn_p0 + a.Cn_p_alpha * alpha) * p)
          + a.Cn_da * da + a.Cn_dr * dr)
    return dict(CL=CL, CY=CY, CD=CD, Cl=Cl, Cm=Cm, Cn=Cn)


def test_euler_and_quaternion_forms_are_the_same_dynamics(euler_model, quat_model, rng):
    xe = random_euler_states(rng, 200)
    u = random_inputs(rng, 200)
    xq = _quat_state(euler_model, xe)
    fe = euler_model.derivatives(0.0, xe, u)
    fq = quat_model.derivatives(0.0, xq, u)
    # dynamics and navigation do not depend on the attitude parametrisation
    np.testing.assert_allclose(fq[:, :6], fe[:, :6], rtol=REL, atol=1e-9)
    np.testing.assert_allclose(fq[:, -3:], fe[:, -3:], rtol=REL, atol=1e-9)
    # chain rule: dQ/dt = dQ/dPhi . dPhi/dt
    h = 1e-6
    for k in range(20):
        ang, rates = xe[k, 6:9], fe[k, 6:9]
        dq = (np.array(euler_to_quat(*(ang + h * rates))) - np.array(euler_to_quat(*(ang - h * rates)))) / (2 * h)
        np.testing.assert_allclose(fq[k, 6:10], dq, atol=1e-8)


def test_aerodynamic_force_in_stability_axes(quat_model, euler_model, rng):
    P = quat_model.params
    xe = random_euler_states(rng, 30)
    u = random_inputs(rng, 30)
    for k in range(30):
        xq = _quat_state(euler_model, xe[k])
        d = quat_model.forces_and_moments(xq, u[k])
        vax, vay, vaz = xq[:3]
        va = math.sqrt(vax**2 + vay**2 + vaz**2)
        alpha, beta = math.atan2(vaz, vax), math.asin(vay / va)
        assert d["Va"] == pytest.approx(va, rel=1e-14)
        assert d["alpha"] == pytest.approx(alpha, rel=1e-13, abs=1e-15)
        assert d["beta"] == pytest.approx(beta, rel=1e-13, abs=1e-15)
        c = _coefficients_eq14_15(P.aero, alpha, beta, va, *xq[3:6], float(d["H_LG"]), *u[k, 1:], P.mean_chord_m)
        for name, value in c.items():
            assert d["coefficients"][name] == pytest.approx(value, rel=1e-12, abs=1e-14), name
        qs = 0.5 * P.density_kg_m3 * va**2 * P.wing_area_m2
        F = d["F_aero"]
        x_s = np.array([math.cos(alpha), 0.0, math.sin(alpha)])  # stability x: drag acts against it
        z_s = np.array([-math.sin(alpha), 0.0, math.cos(alpha)])  # stability z: lift acts against it
        assert F @ x_s == pytest.approx(-qs * c["CD"], rel=1e-12)
        assert F @ z_s == pytest.approx(-qs * c["CL"], rel=1e-12)
        assert F[1] == pytest.approx(qs * c["CY"], rel=1e-12)


def test_aerodynamic_force_in_wind_axes_has_drag_along_the_airspeed(a310, euler_model, rng):
    wind_model = a310.model(aero_axes="wind")
    P = wind_model.params
    xe = random_euler_states(rng, 30)
    u = random_inputs(rng, 30)
    for k in range(30):
        xq = _quat_state(euler_model, xe[k])
        d = wind_model.forces_and_moments(xq, u[k])
        qs = 0.5 * P.density_kg_m3 * d["Va"] ** 2 * P.wing_area_m2
        e_v = xq[:3] / np.linalg.norm(xq[:3])
        assert d["F_aero"] @ e_v == pytest.approx(-qs * d["coefficients"]["CD"], rel=1e-12)
        # side force along y_wind, lift along -z_wind (Rotation: body = Ry(alpha) Rz(-beta) wind)
        R = Rotation.from_euler("YZ", [-float(d["alpha"]), float(d["beta"])]).as_matrix()
        np.testing.assert_allclose(R[:, 0], e_v, atol=1e-12)
        assert d["F_aero"] @ R[:, 1] == pytest.approx(qs * d["coefficients"]["CY"], rel=1e-12, abs=1e-6)
        assert d["F_aero"] @ R[:, 2] == pytest.approx(-qs * d["coefficients"]["CL"], rel=1e-12)


def test_gravity_thrust_and_newton_euler_equations(quat_model, euler_model, rng):
    P = quat_model.params
    I = P.inertia_matrix
    xe = random_euler_states(rng, 30)
    u = random_inputs(rng, 30)
    for k in range(30):
        xq = _quat_state(euler_model, xe[k])
        d = quat_model.forces_and_moments(xq, u[k])
        R_bv = Rotation.from_euler("ZYX", xe[k, 8:5:-1]).as_matrix()
        np.testing.assert_allclose(d["F_gravity"], R_bv.T @ [0, 0, P.mass_kg * P.gravity_m_s2], rtol=1e-12, atol=1e-6)
        thrust = 876000.0 * u[k, 0] - 852000.0  # docs/a310_benchmark.md
        assert d["thrust_N"] == pytest.approx(thrust, rel=1e-14)
        np.testing.assert_allclose(d["M_engine"], np.cross([0, 0, P.engine_offset_z_m], [thrust, 0, 0]), atol=1e-6)
        f = d["xdot"]
        V, W = xq[:3], xq[3:6]
        F = d["F_aero"] + d["F_gravity"] + d["F_engine"]
        np.testing.assert_allclose(P.mass_kg * (f[:3] + np.cross(W, V)), F, rtol=1e-11, atol=1e-5)
        np.testing.assert_allclose(I @ f[3:6] + np.cross(W, I @ W), d["M_total"], rtol=1e-11, atol=1e-3)
        np.testing.assert_allclose(f[10:13], R_bv @ V, rtol=1e-12, atol=1e-9)


def test_moment_of_the_aerodynamic_force_about_an_offset_cg(euler_model, rng):
    aft = tsdesign.load_aircraft("a310", overrides={"mass.xcg_percent_mac": 30.0})
    model = aft.model()
    P = model.params
    assert P.aero_center_x_m == pytest.approx((-0.21 + 0.3) * 7.5)
    xe = random_euler_states(rng, 10)
    u = random_inputs(rng, 10)
    for k in range(10):
        xq = _quat_state(euler_model, xe[k])
        d = model.forces_and_moments(xq, u[k])
        qsc = 0.5 * P.density_kg_m3 * d["Va"] ** 2 * P.wing_area_m2 * P.mean_chord_m
        c = d["coefficients"]
        expected = (qsc * np.array([c["Cl"], c["Cm"], c["Cn"]]) + np.cross([P.aero_center_x_m, 0, 0], d["F_aero"])
                    + d["M_engine"])
        np.testing.assert_allclose(d["M_total"], expected, rtol=1e-12, atol=1e-3)


def test_wind_enters_through_the_air_velocity_eq16(quat_model, euler_model, rng):
    xe = random_euler_states(rng, 20)
    u = random_inputs(rng, 20)
    for k in range(20):
        wind = rng.uniform(-15, 15, 3)
        x_air = _quat_state(euler_model, xe[k])
        R_bv = Rotation.from_euler("ZYX", xe[k, 8:5:-1]).as_matrix()
        x_wind = x_air.copy()
        x_wind[:3] = x_air[:3] + R_bv.T @ wind  # same air velocity, different ground velocity
        a = quat_model.forces_and_moments(x_air, u[k])
        b = quat_model.forces_and_moments(x_wind, u[k], wind)
        np.testing.assert_allclose(b["F_aero"], a["F_aero"], rtol=1e-11)
        np.testing.assert_allclose(b["M_total"], a["M_total"], rtol=1e-11, atol=1e-3)
        assert b["alpha"] == pytest.approx(a["alpha"], abs=1e-12)


def test_gear_height_is_the_rotated_gear_position(quat_model, euler_model, rng):
    P = quat_model.params
    xe = random_euler_states(rng, 20)
    for k in range(20):
        R_bv = Rotation.from_euler("ZYX", xe[k, 8:5:-1]).as_matrix()
        gear_ned = xe[k, 9:12] + R_bv @ [P.gear_x_m, 0.0, P.gear_z_m]
        assert euler_model.gear_height_m(xe[k]) == pytest.approx(-gear_ned[2], rel=1e-13)
        assert quat_model.gear_height_m(_quat_state(euler_model, xe[k])) == pytest.approx(-gear_ned[2], rel=1e-12)


def test_ground_effect_adds_CLH_at_the_runway(quat_model, level_trim):
    x_high = level_trim.x.copy()
    x_low = level_trim.x.copy()
    x_low[12] = x_high[12] + quat_model.gear_height_m(x_high)  # gear on the runway
    assert quat_model.gear_height_m(x_low) == pytest.approx(0.0, abs=1e-9)
    c_high = quat_model.forces_and_moments(x_high, level_trim.u)["coefficients"]
    c_low = quat_model.forces_and_moments(x_low, level_trim.u)["coefficients"]
    a = quat_model.params.aero
    assert c_low["CL"] - c_high["CL"] == pytest.approx(a.CL_H * (1 - math.exp(-a.lambda_L_per_m * 500)), rel=1e-12)
    alpha = level_trim.info["alpha_rad"]
    dcm = (a.Cm_H0 + a.Cm_H_alpha * alpha) * (1 - math.exp(-a.lambda_m_per_m * 500))
    assert c_low["Cm"] - c_high["Cm"] == pytest.approx(dcm, rel=1e-10)


def test_batch_evaluation_equals_pointwise(quat_model, euler_model, rng):
    xq = _quat_state(euler_model, random_euler_states(rng, 7))
    u = random_inputs(rng, 7)
    batch = quat_model.derivatives(0.0, xq, u)
    for k in range(7):
        np.testing.assert_array_equal(batch[k], quat_model.derivatives(0.0, xq[k], u[k]))
    assert quat_model.derivatives(0.0, xq.reshape(7, 1, 13), u.reshape(7, 1, 4)).shape == (7, 1, 13)


def test_linearize_matches_the_derivative_of_a_perturbation(quat_model, level_trim):
    A, B = quat_model.linearize(level_trim.x, level_trim.u)
    assert A.shape == (13, 13) and B.shape == (13, 4)
    rng = np.random.default_rng(3)
    dx = rng.normal(size=13) * 1e-4
    du = rng.normal(size=4) * 1e-5
    f0 = quat_model.derivatives(0.0, level_trim.x, level_trim.u)
    f1 = quat_model.derivatives(0.0, level_trim.x + dx, level_trim.u + du)
    np.testing.assert_allclose(f1 - f0, A @ dx + B @ du, rtol=1e-3, atol=1e-9)
    # textbook structure: elevator moves pitch acceleration, thrust moves u'
    assert B[4, 2] < 0 and B[0, 0] > 0


def test_zero_airspeed_is_rejected(quat_model, level_trim):
    x = level_trim.x.copy()
    x[:3] = 0.0
    with pytest.raises(OutOfValidityDomain, match=r"Va = 0 is outside"):
        quat_model.derivatives(0.0, x, level_trim.u)


def test_unknown_options_are_rejected(a310):
    with pytest.raises(ValueError, match="attitude must be"):
        a310.model(attitude="rodrigues")
    with pytest.raises(ValueError, match="aero_axes must be"):
        a310.model(aero_axes="body")
    with pytest.raises(ValueError, match=r"unknown model option\(s\) \['engine'\]; the a310 plant has"):
        a310.model(engine="lag")
