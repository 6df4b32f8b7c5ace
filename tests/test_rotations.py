"""Frames and attitude of [B24] Section 2.1 against scipy's Rotation."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tsdesign.aircraft import rotations as rot

TOL = 1e-13  # round-off on unit-size rotation elements


def _mat(elems):
    return np.array(elems, dtype=float).reshape(3, 3)


@pytest.fixture
def angles(rng):
    return rng.uniform([-3, -1.5, -3], [3, 1.5, 3], (50, 3))


def test_euler_dcm_is_the_zyx_rotation(angles):
    for phi, theta, psi in angles:
        ref = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
        np.testing.assert_allclose(_mat(rot.euler_to_dcm(phi, theta, psi)), ref, atol=TOL)


def test_quaternion_dcm_eq2_matches_scipy_and_is_orthonormal(angles):
    for phi, theta, psi in angles:
        q = rot.euler_to_quat(phi, theta, psi)
        R = _mat(rot.quat_to_dcm(*q))
        ref = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()  # scipy: scalar last
        np.testing.assert_allclose(R, ref, atol=TOL)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=TOL)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=TOL)


def test_eq3_inverts_the_quaternion(angles):
    for phi, theta, psi in angles:
        back = rot.quat_to_euler(*rot.euler_to_quat(phi, theta, psi))
        np.testing.assert_allclose(back, [phi, theta, psi], atol=1e-12)


def test_quaternion_kinematics_eq4_follow_a_constant_body_rate(rng):
    # R(t + h) = R(t) exp([omega] h): d/dt of the quaternion by central differences
    for _ in range(20):
        q0 = rng.normal(size=4)
        q0 /= np.linalg.norm(q0)
        omega = rng.uniform(-1, 1, 3)
        R0 = Rotation.from_quat([q0[1], q0[2], q0[3], q0[0]])
        h = 1e-6

        def quat_at(s, R0=R0, omega=omega, q0=q0):
            qs = (R0 * Rotation.from_rotvec(omega * s)).as_quat()
            qs = np.array([qs[3], qs[0], qs[1], qs[2]])
            return qs if qs @ q0 > 0 else -qs

        fd = (quat_at(h) - quat_at(-h)) / (2 * h)
        np.testing.assert_allclose(rot.quat_rates(*q0, *omega), fd, atol=1e-9)


def test_euler_rates_follow_a_constant_body_rate(rng):
    for _ in range(20):
        phi, theta, psi = rng.uniform([-1, -1, -3], [1, 1, 3])
        omega = rng.uniform(-1, 1, 3)
        R0 = Rotation.from_euler("ZYX", [psi, theta, phi])
        h = 1e-6
        e = [(R0 * Rotation.from_rotvec(omega * s)).as_euler("ZYX")[::-1] for s in (h, -h)]
        fd = (e[0] - e[1]) / (2 * h)
        np.testing.assert_allclose(rot.euler_rates(phi, theta, *omega), fd, atol=1e-8)


def test_wind_to_body_eq5_rotates_the_airspeed_onto_x_wind(rng):
    for _ in range(20):
        alpha, beta = rng.uniform(-1.2, 1.2, 2)
        R = _mat(rot.wind_to_body(alpha, beta))
        va = np.array([np.cos(alpha) * np.cos(beta), np.sin(beta), np.sin(alpha) * np.cos(beta)])
        np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], va, atol=TOL)  # x_wind along V_a
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=TOL)
        np.testing.assert_allclose(_mat(rot.stability_to_body(alpha)), _mat(rot.wind_to_body(alpha, 0.0)), atol=TOL)


def test_corrected_eq6_quaternion_gives_eq5_and_the_printed_one_does_not():
    alpha, beta = 0.3, 0.2
    R5 = _mat(rot.wind_to_body(alpha, beta))
    np.testing.assert_allclose(_mat(rot.quat_to_dcm(*rot.wind_to_body_quaternion(alpha, beta))), R5, atol=TOL)
    a, b = alpha / 2, beta / 2
    printed = (np.cos(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(b) * np.sin(a), np.cos(a) * np.sin(b))
    assert not np.allclose(_mat(rot.quat_to_dcm(*printed)), R5, atol=1e-3)
