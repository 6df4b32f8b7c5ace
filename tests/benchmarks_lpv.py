"""qLPV benchmarks with known TP structure (docs/tp_model_transformation.md §3)."""

import numpy as np


def wing_lpv(P):
    """Prototypical aeroelastic wing section, p = (U, alpha): ranks 3 x 2."""
    U, al = P[:, 0], P[:, 1]
    a, b, m, Ia = -0.4, 0.135, 12.387, 0.065
    ch, ca, kh, rho = 27.43, 0.036, 2844.4, 1.225
    cla, clb = 6.28, 3.358
    cma, cmb = (0.5 + a) * cla, -0.635
    xa = -0.3533 - a
    d = m * (Ia - m * xa**2 * b**2)
    k1 = Ia * kh / d
    k2 = (Ia * rho * b * cla + m * xa * b**3 * rho * cma) / d
    k3 = -m * xa * b * kh / d
    k4 = (-m * xa * b**2 * rho * cla - m * rho * b**2 * cma) / d
    c1 = (Ia * (ch + rho * U * b * cla) + m * xa * rho * U * b**3 * cma) / d
    c2 = (Ia * rho * U * b**2 * cla * (0.5 - a) - m * xa * b * ca + m * xa * rho * U * b**4 * cma * (0.5 - a)) / d
    c3 = (-m * xa * b * ch - m * xa * rho * U * b**2 * cla - m * rho * U * b**2 * cma) / d
    c4 = (m * ca - m * xa * rho * U * b**3 * cla * (0.5 - a) - m * rho * U * b**3 * cma * (0.5 - a)) / d
    g3 = (-Ia * rho * b * clb - m * xa * b**3 * rho * cmb) / d
    g4 = (m * xa * b**2 * rho * clb + m * rho * b**2 * cmb) / d
    ka = 2.82 * (1 - 22.1 * al + 1315.5 * al**2 - 8580 * al**3 + 17289.7 * al**4)
    pa = -m * xa * b * ka / d
    qa = m * ka / d
    N = P.shape[0]
    A = np.zeros((N, 4, 4))
    A[:, 0, 2] = 1
    A[:, 1, 3] = 1
    A[:, 2, 0] = -k1
    A[:, 2, 1] = -k2 * U**2 - pa
    A[:, 2, 2] = -c1
    A[:, 2, 3] = -c2
    A[:, 3, 0] = -k3
    A[:, 3, 1] = -k4 * U**2 - qa
    A[:, 3, 2] = -c3
    A[:, 3, 3] = -c4
    B = np.zeros((N, 4, 1))
    B[:, 2, 0] = g3 * U**2
    B[:, 3, 0] = g4 * U**2
    return A, B


WING_DOMAIN = [(14.0, 25.0), (-0.3, 0.3)]


def tora_lpv(P):
    """TORA / RTAC, p = (x3, x4): ranks 5 x 2."""
    x3, x4 = P[:, 0], P[:, 1]
    eps = 0.2
    F = eps * x4 * np.sin(x3)
    G = eps * np.cos(x3)
    H = 1 - eps**2 * np.cos(x3) ** 2
    N = P.shape[0]
    A = np.zeros((N, 4, 4))
    A[:, 0, 1] = 1
    A[:, 1, 0] = -1 / H
    A[:, 1, 3] = F / H
    A[:, 2, 3] = 1
    A[:, 3, 0] = G / H
    A[:, 3, 3] = -F * G / H
    B = np.zeros((N, 4, 1))
    B[:, 1, 0] = -G / H
    B[:, 3, 0] = 1 / H
    return A, B


TORA_DOMAIN = [(-np.pi / 4, np.pi / 4), (-0.5, 0.5)]
