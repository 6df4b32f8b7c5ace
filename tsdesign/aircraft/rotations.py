"""Attitude representations and frame rotations of [B24] Section 2.1.

All functions broadcast over leading axes and work on numpy scalars too (the
single-state simulation path).  Conventions: NED Earth-linked frame, body
axes x forward / y right wing / z down, roll-pitch-yaw (3-2-1) Euler angles,
scalar-first unit quaternion Q = (q0, q1, q2, q3).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "quat_to_dcm",
    "euler_to_dcm",
    "dcm_of_cosines",
    "euler_to_quat",
    "quat_to_euler",
    "quat_rates",
    "euler_rates",
    "wind_to_body",
    "stability_to_body",
    "wind_to_body_quaternion",
]


def quat_to_dcm(q0, q1, q2, q3):
    """R_{b->v}(Q) of [B24] eq. (2), returned as the nine elements r11..r33.

    Valid for a unit quaternion (no normalisation is applied here).
    """
    q00, q11, q22, q33 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
    r11 = q00 + q11 - q22 - q33
    r12 = 2.0 * (q1 * q2 - q3 * q0)
    r13 = 2.0 * (q1 * q3 + q2 * q0)
    r21 = 2.0 * (q1 * q2 + q3 * q0)
    r22 = q00 - q11 + q22 - q33
    r23 = 2.0 * (q2 * q3 - q1 * q0)
    r31 = 2.0 * (q1 * q3 - q2 * q0)
    r32 = 2.0 * (q2 * q3 + q1 * q0)
    r33 = q00 - q11 - q22 + q33
    return r11, r12, r13, r21, r22, r23, r31, r32, r33


def euler_to_dcm(phi, theta, psi):
    """R_{b->v} = Rz(psi) Ry(theta) Rx(phi) from roll-pitch-yaw angles.

    Element (1,2) is s(phi)s(theta)c(psi) - c(phi)s(psi): the textbook matrix,
    not the published implementation with a sign typo (docs/a310_benchmark.md).
    """
    return dcm_of_cosines(np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi))


def dcm_of_cosines(cf, sf, ct, st, cp, sp):
    """:func:`euler_to_dcm` from the cosines and sines of φ, θ, ψ: plain arithmetic, for
    arrays, floats, or compiled by numba (the landing loop's kernel, tsdesign.landing.compiled)."""
    r11 = ct * cp
    r12 = sf * st * cp - cf * sp
    r13 = cf * st * cp + sf * sp
    r21 = ct * sp
    r22 = sf * st * sp + cf * cp
    r23 = cf * st * sp - sf * cp
    r31 = -st
    r32 = sf * ct
    r33 = cf * ct
    return r11, r12, r13, r21, r22, r23, r31, r32, r33


def euler_to_quat(phi, theta, psi):
    """Unit quaternion of the 3-2-1 Euler angles (inverse of eq. (3))."""
    cf, sf = np.cos(0.5 * phi), np.sin(0.5 * phi)
    ct, st = np.cos(0.5 * theta), np.sin(0.5 * theta)
    cp, sp = np.cos(0.5 * psi), np.sin(0.5 * psi)
    q0 = cf * ct * cp + sf * st * sp
    q1 = sf * ct * cp - cf * st * sp
    q2 = cf * st * cp + sf * ct * sp
    q3 = cf * ct * sp - sf * st * cp
    return q0, q1, q2, q3


def quat_to_euler(q0, q1, q2, q3):
    """Euler angles (phi, theta, psi) of [B24] eq. (3).

    The printed tan^-1 are evaluated as two-argument arctangents (full-circle
    roll and heading); the arcsine argument is clipped to [-1, 1] against
    round-off.  psi is wrapped to (-pi, pi]: unwrap it before comparing
    trajectories.
    """
    phi = np.arctan2(2.0 * (q2 * q3 + q0 * q1), q3 * q3 - q2 * q2 - q1 * q1 + q0 * q0)
    theta = -np.arcsin(np.clip(2.0 * (q1 * q3 - q0 * q2), -1.0, 1.0))
    psi = np.arctan2(2.0 * (q2 * q1 + q0 * q3), -q3 * q3 - q2 * q2 + q1 * q1 + q0 * q0)
    return phi, theta, psi


def quat_rates(q0, q1, q2, q3, p, q, r):
    """Q' = 1/2 T(Q) Omega, [B24] eq. (4)."""
    dq0 = 0.5 * (-q1 * p - q2 * q - q3 * r)
    dq1 = 0.5 * (q0 * p - q3 * q + q2 * r)
    dq2 = 0.5 * (q3 * p + q0 * q - q1 * r)
    dq3 = 0.5 * (-q2 * p + q1 * q + q0 * r)
    return dq0, dq1, dq2, dq3


def euler_rates(phi, theta, p, q, r):
    """Roll-pitch-yaw angle rates from body rates (the CALC Euler form)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, tt = np.cos(theta), np.tan(theta)
    qs_rc = q * sf + r * cf
    return p + tt * qs_rc, q * cf - r * sf, qs_rc / ct


def wind_to_body(alpha, beta):
    """R_{w->b}(alpha, beta) of [B24] eq. (5), as nine elements."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    cb, sb = np.cos(beta), np.sin(beta)
    zero = 0.0 * alpha
    return ca * cb, -ca * sb, -sa, sb, cb, zero, sa * cb, -sa * sb, ca


def stability_to_body(alpha):
    """R_{s->b}(alpha): the rotation with alpha only that CALC applies to the
    aerodynamic forces (docs/a310_benchmark.md), i.e. eq. (5) at beta = 0."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    zero = 0.0 * alpha
    one = zero + 1.0
    return ca, zero, -sa, zero, one, zero, sa, zero, ca


def wind_to_body_quaternion(alpha, beta):
    """Quaternion q_{w->b} whose eq. (2) matrix is eq. (5).

    [B24] eq. (6) prints (c a c b, s a s b, c b s a, c a s b) with half angles;
    fed to eq. (2) that is not eq. (5).  The rotation of eq. (5) needs
    (c a c b, -s a s b, -s a c b, c a s b) (half angles a = alpha/2,
    b = beta/2); eq. (7), the matrix written with it, is garbled in print and
    is replaced by eq. (2) here.  Checked in tests/test_rotations.py.
    """
    ca, sa = np.cos(0.5 * alpha), np.sin(0.5 * alpha)
    cb, sb = np.cos(0.5 * beta), np.sin(0.5 * beta)
    return ca * cb, -sa * sb, -sa * cb, ca * sb
