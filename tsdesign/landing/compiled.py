"""The 6-DOF landing loop's right-hand side, compiled (numba).

A batch of landings spends two thirds of its time in the closed loop's
right-hand side (:meth:`tsdesign.sim.loop.ClosedLoop.evaluate`): a few hundred numpy
calls per evaluation, each over all rows, about 0.7 ms per call whatever the
batch plus 1.7 µs per run (docs/integration.md §3).  :class:`CompiledLandingLoop`
evaluates the same equations row by row in one compiled loop:

* the A310 6-DOF model in the runway frame with Euler attitude and CALC's
  stability-axes aerodynamic force — :mod:`tsdesign.aircraft.a310`
  (``A310Model._evaluate``, [B24] eqs. (8)-(18)) and
  :mod:`tsdesign.aircraft.a310_runway` — with each run's parameters;
* the mean wind's logarithmic profile (:mod:`.wind_profile`, eq. (1)) and the
  run's Dryden field interpolated in time (:class:`.turbulence.Turbulence`);
* the glide path, flare, localizer and decrab references
  (:class:`.guidance.RunwayPath`);
* the law's air-relative or state premises (:class:`.air_data.AirRelativePremises`),
  the TS weights (:meth:`~tsdesign.polytope.ts_model.TSModel.weights`, held at
  the box edge), the PDC blend of the rules' gains
  (:meth:`~tsdesign.lmi.design_record.Design.gains_rows`) and
  u = u0 + K(β)ξ + N(β)(r − y0) ([C] eq. (14));
* the actuators' lags with position and rate limits
  (:class:`~tsdesign.aircraft.actuators.ActuatorSet`), the reference model, the
  output-error integrals and their anti-windup (back-calculation, clamping or none);
* an observer where the law has one (:class:`~tsdesign.sim.estimator.Estimator`, eq. O-1 of
  :mod:`tsdesign.lmi.observer`): the law feeding back its estimate (or the measured states as
  sensed, ``law_reads = "measured"``) and the estimate's rates.

It is a second implementation of those blocks' formulas, written in the same
order of operations, fed by each block's public packing (``as_rows``,
``parameters_of_runs``, ``series``, ``layout``, ``validity_box``,
``as_arrays``); the numpy ones stay the reference.
``tests/test_compiled.py`` checks it against them: every output of random
states, tiled Jacobian evaluations, free limits, wind offsets and diverged
rows to round-off, and whole landings to the step-halving check's tolerance.
Each row is its own loop iteration, so a run's numbers do not depend on the
batch around it (the property :mod:`tsdesign.sim.rows` guarantees for the numpy loop).

numba, not hand-written C: it compiles this Python subset with LLVM, caches
the machine code beside the module, and needs no compiler on the user's
machine.  What the kernel does not cover (the plane-of-symmetry channel,
quaternion attitude, ILS-sensed positions, non-PDC laws F(β)X(β)⁻¹, premises
that are not states) is flown by the numpy loop: :func:`landing_loop` returns
the loop as it is, and the record says so (``rhs``: "numpy (...)", with the
reason).  The PDC design and the gain-scheduled baseline's vertex blend are both
covered (u = Σβ_j(K_j ξ + N_j r)).

A second kernel, :class:`CompiledBaselineLoop` (:func:`_baseline_rows`), flies the
benchmark's own autoland (:mod:`.calc_baseline`, a law with states of its own:
ClosedLoop's equations for such a law) under the benchmark's protocol: the same
aircraft, the mean wind (constant or the run's field) with the benchmark's
build-up (:class:`.wind_profile.CalcBuildUp`), the ILS receiver's currents, sensed
positions and deviations (:class:`.ils.ILSReceiver`, its noise series
interpolated in time) or the true ones, the runway path with the build-up, the
law's couplers, inner loops, flare and decrab, the actuators, the reference model
and the output-error integrals.  ``tests/test_compiled.py`` checks it against the
numpy loop as for the first.  Its batches' RK4 substeps of an output interval run in one compiled
call too (:meth:`CompiledBaselineLoop.fused_substeps`, :func:`_baseline_rk4`: the stepper's
arithmetic operation for operation, the same states to the last bit; a third of a protocol
batch's time was the numpy stages' per-call overhead).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..aircraft.a310 import gyroscopic_moments
from ..aircraft.rotations import dcm_of_cosines
from ..sim.laws import FixedOffsets, PDCLaw
from ..sim.loop import ClosedLoop, Evaluation
from ..sim.steppers.base import AIRLESS
from .air_data import AirRelativePremises
from .guidance import RunwayPath
from .turbulence import Turbulence
from .wind_profile import (
    CALC_FULL_HEIGHT_M,
    CALC_START_FACTOR,
    PROFILE_HEIGHTS_M,
    REFERENCE_HEIGHT_M,
    ROUGHNESS_M,
    CalcBuildUp,
    WindShear,
)

__all__ = ["CompiledBaselineLoop", "CompiledLandingLoop", "landing_loop"]

# the aircraft's parameters the kernel reads, per run (A310Parameters' fields), in this order
PLANT_FIELDS = ("mass_kg", "Ixx_kg_m2", "Iyy_kg_m2", "Izz_kg_m2", "Ixz_kg_m2", "wing_area_m2", "mean_chord_m",
                "engine_offset_z_m", "aero_center_x_m", "gear_x_m", "gear_z_m", "thrust_per_epr_N",
                "thrust_offset_N", "density_kg_m3", "gravity_m_s2", "runway_slope")
# the aerodynamic coefficients (A310Aero's fields, the same for every run), in this order
AERO_FIELDS = ("CL0", "CL_alpha", "CL_q", "CL_de", "CL_H", "lambda_L_per_m", "CD0", "CD_alpha", "CD_alpha2",
               "CY_beta", "CY_dr", "Cl_beta", "Cl_p", "Cl_r0", "Cl_r_alpha", "Cl_da", "Cl_dr", "Cm0", "Cm_alpha",
               "Cm_q", "Cm_de", "Cm_H0", "Cm_H_alpha", "lambda_m_per_m", "Cn_beta0", "Cn_beta_alpha", "Cn_p0",
               "Cn_p_alpha", "Cn_r", "Cn_da", "Cn_dr")
# the guidance's fields per run (RunwayPath), in this order
GUIDANCE_FIELDS = ("u_approach_m_s", "glide_slope_rad", "aim_point_m", "touchdown_cg_height_m", "lead_s",
                   "flare_height_m", "touchdown_sink_m_s", "fade_s", "runway_slope", "speed_lead_s", "wind_shear",
                   "shear_start_factor", "shear_speed_m_s", "crab_rad", "decrab_height_m")
ANTI_WINDUP_CODES = {"none": 0, "clamp": 1, "back-calculation": 2}

_H_LO, _H_HI = PROFILE_HEIGHTS_M
_Z0 = ROUGHNESS_M
_LOG_REF = math.log(REFERENCE_HEIGHT_M / ROUGHNESS_M)
_EPS = float(np.finfo(float).eps)

# the numpy modules' plain-arithmetic formulas, compiled as they are
_dcm = numba.njit(cache=True)(dcm_of_cosines)
_gyroscopic_moments = numba.njit(cache=True)(gyroscopic_moments)


@numba.njit(cache=True)
def _log_factor(h):  # wind_profile.log_profile_factor, eq. (1)
    if h < _H_LO:
        h = _H_LO
    elif h > _H_HI:
        h = _H_HI
    return math.log(h / _Z0) / _LOG_REF


@numba.njit(cache=True)
def _clip(v, lo, hi):  # np.minimum(np.maximum(v, lo), hi)
    if v < lo:
        v = lo
    if v > hi:
        v = hi
    return v


@numba.njit(cache=True)
def _a310_runway_rates(x, u, wn, we, wd, P, A, trig, out):
    """A310RunwayApproach.derivatives of one run: x (12,) = (u, v, w, p, q, r, φ, θ, ψ, h, y, x_pos),
    u (4,) = (EPR, δa, δe, δr), wind NED; ``out`` (12,) gets ẋ (NaN without airspeed, where the
    one-aircraft model raises).  A310Model._evaluate (Euler, stability axes), term by term;
    ``trig`` holds (cos φ, sin φ, cos θ, sin θ, cos ψ, sin ψ) of x.  Returns the airspeed (m/s)."""
    ub, vb, wb, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    theta = x[7]
    z_pos, x_pos = -x[9], x[11]
    epr, da, de, dr = u[0], u[1], u[2], u[3]
    mass, Ixx, Iyy, Izz, Ixz = P[0], P[1], P[2], P[3], P[4]
    S, cbar, ez_eng, xa, gx, gz, tpe, toff, rho, grav, slope = (P[5], P[6], P[7], P[8], P[9], P[10], P[11],
                                                               P[12], P[13], P[14], P[15])
    # rotations.euler_to_dcm
    cf, sf, ct, st, cp, sp = trig[0], trig[1], trig[2], trig[3], trig[4], trig[5]
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = _dcm(cf, sf, ct, st, cp, sp)
    # eq. (16)
    vax = ub - (r11 * wn + r21 * we + r31 * wd)
    vay = vb - (r12 * wn + r22 * we + r32 * wd)
    vaz = wb - (r13 * wn + r23 * we + r33 * wd)
    va = math.sqrt(vax * vax + vay * vay + vaz * vaz)
    if not va > 0.0:
        for k in range(12):
            out[k] = np.nan
        return va
    alpha = math.atan2(vaz, vax)
    beta = math.asin(_clip(vay / va, -1.0, 1.0))
    h_lg = -(z_pos + r31 * gx + r33 * gz) - slope * (x_pos + r11 * gx + r13 * gz)
    # ExactTerms.coefficients, eqs. (14)-(15)
    k = cbar / va
    CL = A[0] + A[1] * alpha + k * A[2] * q + A[3] * de + A[4] * math.exp(-A[5] * h_lg)
    CY = A[9] * beta + A[10] * dr
    CD = A[6] + A[7] * alpha + A[8] * alpha * alpha
    Cl = A[11] * beta + k * (A[12] * p + (A[13] + A[14] * alpha) * r) + A[15] * da + A[16] * dr
    Cm = A[17] + A[18] * alpha + k * A[19] * q + A[20] * de + (A[21] + A[22] * alpha) * math.exp(-A[23] * h_lg)
    Cn = (A[24] + A[25] * alpha) * beta + k * (A[28] * r + (A[26] + A[27] * alpha) * p) + A[29] * da + A[30] * dr
    # eqs. (11), (18), stability axes
    qs = 0.5 * rho * va * va * S
    cx, cz = -CD, -CL
    ca, sa = math.cos(alpha), math.sin(alpha)
    fax = qs * (ca * cx + (-sa) * cz)
    fay = qs * CY
    faz = qs * (sa * cx + ca * cz)
    # eqs. (9), (10)
    thrust = tpe * epr + toff
    mg = mass * grav
    fx = fax + thrust + mg * r31
    fy = fay + mg * r32
    fz = faz + mg * r33
    # eqs. (12)-(13)
    qsc = qs * cbar
    mx = qsc * Cl
    my = qsc * Cm - xa * faz + ez_eng * thrust
    mz = qsc * Cn + xa * fay
    # eq. (8)
    du = fx / mass - (q * wb - r * vb)
    dv = fy / mass - (r * ub - p * wb)
    dw = fz / mass - (p * vb - q * ub)
    ex, ey, ez = _gyroscopic_moments(p, q, r, mx, my, mz, Ixx, Iyy, Izz, Ixz)
    det = Ixx * Izz - Ixz**2
    i11, i13, i33 = Izz / det, -Ixz / det, Ixx / det
    # rotations.euler_rates
    tt = math.tan(theta)
    qs_rc = q * sf + r * cf
    out[0], out[1], out[2] = du, dv, dw
    out[3], out[4], out[5] = i11 * ex + i13 * ez, ey / Iyy, i13 * ex + i33 * ez
    out[6], out[7], out[8] = p + tt * qs_rc, q * cf - r * sf, qs_rc / ct
    # the runway frame: h = -z, y east, x north
    out[9] = -(r31 * ub + r32 * vb + r33 * wb)
    out[10] = r21 * ub + r22 * vb + r23 * wb
    out[11] = r11 * ub + r12 * vb + r13 * wb
    return va


@numba.njit(cache=True)
def _glide_references(t, h, xpos, vg, G, slope):
    """GlidePath.references of one run (G: its GUIDANCE_FIELDS; ``slope`` = tan(-glide slope), a
    constant of the run) before the speed reference's wind terms: (r_u, r_h, the c.g. height above
    the touchdown height)."""
    u_app, aim, tdh, lead, flare_h, sink, fs, rs, speed_lead = G[0], G[2], G[3], G[4], G[5], G[6], G[7], G[8], G[9]
    above = h - tdh - rs * xpos
    fade = 1.0 - math.exp(-t / fs) if fs > 0 else 1.0
    tau = flare_h / max(vg * (slope + rs) - sink, 0.1)
    if above > flare_h:
        rate = -vg * slope
        base = tdh + rs * aim + (aim - xpos) * slope
    else:
        fade = 1.0
        rate = rs * vg - (above + tau * sink) / tau
        base = h
    return u_app + fade * speed_lead * rate, base + fade * lead * rate, above


@numba.njit(cache=True)
def _references(t, x, G, trig, r):
    """RunwayPath.__call__ of one run (G: its GUIDANCE_FIELDS): r (4,) = (u, h, y, ψ) references."""
    rs = G[8]
    sheared, ssf, ssp, crab, dh = G[10] != 0.0, G[11], G[12], G[13], G[14]
    h, xpos = x[9], x[11]
    if sheared:
        crab = math.asin(math.sin(crab) * _log_factor(h - rs * xpos) / ssf)
    # guidance.north_speed: the first row of R_{b->v} applied to (u, v, w) (trig: _a310_runway_rates')
    r11, r12, r13 = _dcm(trig[0], trig[1], trig[2], trig[3], trig[4], trig[5])[:3]
    vg = r11 * x[0] + r12 * x[1] + r13 * x[2]
    r_u, r_h, above = _glide_references(t, h, xpos, vg, G, math.tan(-G[1]))
    frac = _clip(2.0 * above / dh - 1.0, 0.0, 1.0) if dh > 0 else 1.0
    if sheared:
        r_u = r_u + ssp * (_log_factor(h - rs * xpos) - ssf)
    r[0] = r_u
    r[1] = r_h
    r[2] = 0.0 * h
    r[3] = crab * frac


@numba.njit(cache=True)
def _premises(xs, pidx, body_col, body_k, att, prem_h, wind, shared, trig, p):
    """AirRelativePremises.__call__ (or the TS model's premise states, without body columns) of one run;
    ``shared``: its φ, θ, ψ are the plant's, whose cosines and sines ``trig`` holds."""
    for c in range(pidx.size):
        p[c] = xs[pidx[c]]
    if body_col.size == 0:
        return
    phi = xs[att[0]] if att[0] >= 0 else 0.0 * xs[att[1]]
    theta = xs[att[1]]
    psi = xs[att[2]] if att[2] >= 0 else 0.0 * xs[att[1]]
    if shared:
        cf, sf, ct, st, cp, sp = trig[0], trig[1], trig[2], trig[3], trig[4], trig[5]
    else:
        cf, sf = math.cos(phi), math.sin(phi)
        ct, st = math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = _dcm(cf, sf, ct, st, cp, sp)
    wn, we, wd = wind[0], wind[1], wind[2]
    if prem_h >= 0:
        f = _log_factor(xs[prem_h])
        wn, we, wd = wn * f, we * f, wd * f
    for j in range(body_col.size):
        k = body_k[j]
        if k == 0:
            b = r11 * wn + r21 * we + r31 * wd
        elif k == 1:
            b = r12 * wn + r22 * we + r32 * wd
        else:
            b = r13 * wn + r23 * we + r33 * wd
        p[body_col[j]] = p[body_col[j]] - b


@numba.njit(cache=True)
def _weights(p, grid, goff, vals, voff, rk, beta, work):
    """TSModel.weights(p, outside="clamp") of one run: each mode's GridWeights interpolation
    (clamped to its grid; the cell of np.searchsorted(side="right") − 1, held to the grid's
    cells), then their product, the last mode's index running fastest."""
    size = 1
    beta[0] = 1.0
    for k in range(p.size):
        g0, n = goff[k], goff[k + 1] - goff[k]
        pc = _clip(p[k], grid[g0], grid[g0 + n - 1])
        c = 0
        while c < n - 2 and grid[g0 + c + 1] <= pc:
            c += 1
        f = (pc - grid[g0 + c]) / (grid[g0 + c + 1] - grid[g0 + c])
        r = rk[k]
        v0 = voff[k] + c * r
        for j in range(r):
            work[j] = vals[v0 + j] + f * (vals[v0 + r + j] - vals[v0 + j])
        if k == 0:
            for j in range(r):
                beta[j] = work[j]
        else:  # in place, from the end: beta[i·r + j] = beta[i]·w_k[j]
            for i in range(size - 1, -1, -1):
                b = beta[i]
                for j in range(r - 1, -1, -1):
                    beta[i * r + j] = b * work[j]
        size *= r


@numba.njit(cache=True)
def _two_products(A, B, j, x, start, y):
    """Row j of A x[start:start + A.shape[1]] + B y, each product summed in order (ClosedLoop's FixedProducts)."""
    a = 0.0
    for k in range(A.shape[1]):
        a += A[j, k] * x[start + k]
    b = 0.0
    for k in range(B.shape[1]):
        b += B[j, k] * y[k]
    return a + b


# a square system is solved by elimination when its pivots stay above this share of the largest
# (then its minimum-norm least-squares solution, numpy's lstsq, is that solution to round-off);
# otherwise by lstsq (gelsd: a row-by-row LAPACK call, some 5-10 µs, for the rank-deficient case)
_PIVOT_RATIO = 1e-10


@numba.njit(cache=True)
def _solve_square(A, b, x, lu):
    """x = A⁻¹b for a square A (n, n) by Gaussian elimination with partial pivoting, in ``lu``
    (n, n + 1); False (x untouched) when a pivot falls below _PIVOT_RATIO of the largest entry."""
    n = A.shape[0]
    big = 0.0
    for i in range(n):
        for j in range(n):
            lu[i, j] = A[i, j]
            big = max(big, abs(A[i, j]))
        lu[i, n] = b[i]
    if not big > 0.0:
        return False
    for c in range(n):
        piv = c
        for i in range(c + 1, n):
            if abs(lu[i, c]) > abs(lu[piv, c]):
                piv = i
        if not abs(lu[piv, c]) > _PIVOT_RATIO * big:
            return False
        if piv != c:
            for j in range(n + 1):
                lu[c, j], lu[piv, j] = lu[piv, j], lu[c, j]
        for i in range(c + 1, n):
            f = lu[i, c] / lu[c, c]
            for j in range(c, n + 1):
                lu[i, j] -= f * lu[c, j]
    for i in range(n - 1, -1, -1):
        acc = lu[i, n]
        for j in range(i + 1, n):
            acc -= lu[i, j] * x[j]
        x[i] = acc / lu[i, i]
    return True


@numba.njit(cache=True)
def _acted_on(Aw, ex, frozen):
    """The integrators the back-calculation acts on: |K3ᵀ excess| > 0 (one run's row of ``frozen``)."""
    for j in range(frozen.size):
        a = 0.0
        for c in range(ex.size):
            a += Aw[c, j] * ex[c]
        frozen[j] = abs(a) > 0.0


@numba.njit(cache=True)
def _row_start(i, z, z0, free, lo_all, hi_all, zi, lo, hi, trig):
    """Row i's state in ``zi`` (its start z0 where z is not finite: returns whether it was not), its
    position limits (none with ``free``) and the cosines and sines of its attitude in ``trig``."""
    nz = z.shape[1]
    bad = False
    for k in range(nz):
        if not math.isfinite(z[i, k]):
            bad = True
    for k in range(nz):
        zi[k] = z0[i, k] if bad else z[i, k]
    for c in range(lo.size):
        lo[c] = -np.inf if free else lo_all[i, c]
        hi[c] = np.inf if free else hi_all[i, c]
    trig[0], trig[1] = math.cos(zi[6]), math.sin(zi[6])  # the attitude's, read several times
    trig[2], trig[3] = math.cos(zi[7]), math.sin(zi[7])
    trig[4], trig[5] = math.cos(zi[8]), math.sin(zi[8])
    return bad


@numba.njit(cache=True)
def _base_wind(i, t, woff, wmode, wconst, wmean, samples, wrows, wdt, w):
    """Row i's wind before its increment (Wind.at): none, its constant mean, or its field interpolated
    in time (turbulence.interpolate_cell and Turbulence.__call__), plus the Jacobian's wind offset."""
    ns = samples.shape[1]
    if wmode == 0:
        for c in range(3):
            w[c] = 0.0
    elif wmode == 1:
        for c in range(3):
            w[c] = wconst[i, c]
    else:
        s = min(max(t[i] / wdt, 0.0), ns - 1.0)
        kc = min(int(math.floor(s + 1e-9)), ns - 2)
        a = min(max(s - kc, 0.0), 1.0)
        row = wrows[i]
        for c in range(3):
            w[c] = wmean[i, c] + (1.0 - a) * samples[row, kc, c] + a * samples[row, kc + 1, c]
    if woff.shape[0] > 0:
        for c in range(3):
            w[c] = w[c] + woff[i, c]


@numba.njit(cache=True)
def _rhs_rows(t, z, z0, free, woff, n, m, nm, ny, nts, ti, yi, lo_all, hi_all, x0, u0, xm0, y0, Am, Bm, Cm, Dm,
              aw, tt, inv_tau, direct, rate_lim, P, A, wmode, wconst, wmean, samples, wrows, wdt, shear_on,
              shear_mean, shear_slope, shear_h, shear_x, G, pidx, body_col, body_k, att, prem_h, prem_wind, prem_shared,
              tslo, tshi, grid, goff, vals, voff, rk, nrules, flat, ne, eA, eB, eL, emi, efeed,
              zd, ucmd, rr, outside, frozen, airless):
    R = z.shape[0]
    nz = z.shape[1]
    keep_frozen = frozen.shape[0] > 0  # frozen (R, ny) of zeros to be set; (0, ny): not asked for
    nxi = nts + nm + ny
    nk = m * nxi
    nflat = flat.shape[1]
    gains = np.empty(nflat)
    zi = np.empty(nz)
    trig = np.empty(6)
    xs = np.empty(nts)
    r = np.empty(ny)
    p = np.empty(pidx.size)
    beta = np.empty(nrules)
    work = np.empty(nrules)
    K = np.empty((m, nxi))
    N = np.empty((m, ny))
    xi = np.empty(nxi)
    u = np.empty(m)
    w = np.empty(3)
    dx = np.empty(n)
    lo = np.empty(m)
    hi = np.empty(m)
    Aw = np.empty((m, ny))
    ex = np.empty(m)
    de = np.empty(ny)
    sol = np.empty(ny)
    lu = np.empty((m, ny + 1))
    eoff = n + m + nm + ny  # the estimate's columns (ne > 0: sim/estimator.py)
    npm = emi.size
    Ab = np.empty((ne, ne))
    Bb = np.empty((ne, m))
    Lb = np.empty((ne, npm))
    innov = np.empty(npm)
    for i in range(R):
        bad = _row_start(i, z, z0, free, lo_all, hi_all, zi, lo, hi, trig)
        # the law (ClosedLoop.law_at): r, premises, weights, gains
        for j in range(nts):
            xs[j] = zi[ti[j]]
        _references(t[i], zi, G[i], trig, r)
        _premises(xs, pidx, body_col, body_k, att, prem_h, prem_wind[i], prem_shared, trig, p)
        out = False
        for c in range(p.size):
            if not (p[c] >= tslo[c] and p[c] <= tshi[c]):
                out = True
        _weights(p, grid, goff, vals, voff, rk, beta, work)
        # Design.gains_rows: Σ_j β_j K_j, each element summed rule by rule (j = 0, 1, ...), the
        # rules in the outer loop so that the elements' sums run side by side
        for k in range(nflat):
            gains[k] = 0.0
        for j in range(nrules):
            b = beta[j]
            for k in range(nflat):
                gains[k] += b * flat[j, k]
        for c in range(m):
            for j in range(nxi):
                K[c, j] = gains[c * nxi + j]
            for j in range(ny):
                N[c, j] = gains[nk + c * ny + j]
        for j in range(nts):  # the TS states the law feeds back: sensed, or the observer's estimate
            xi[j] = (xs[j] if ne == 0 or efeed[j] else zi[eoff + j]) - x0[i, j]
        for j in range(nm):
            xi[nts + j] = zi[n + m + j] - xm0[i, j]
        for j in range(ny):
            xi[nts + nm + j] = zi[n + m + nm + j]
        for c in range(m):
            a = 0.0
            for j in range(nxi):
                a += K[c, j] * xi[j]
            b = 0.0
            for j in range(ny):
                b += N[c, j] * (r[j] - y0[i, j])
            ucmd[i, c] = u0[i, c] + a + b
        # the actuators (ActuatorSet.output, .rates)
        for c in range(m):
            u[c] = _clip(ucmd[i, c], lo[c], hi[c]) if direct[c] else zi[n + c]
            rate = (_clip(ucmd[i, c], lo[c], hi[c]) - zi[n + c]) * inv_tau[c]
            zd[i, n + c] = min(max(rate, -rate_lim[c]), rate_lim[c])
        # the wind: the mean or the run's turbulent field, an offset (the Jacobian's wind columns), the shear
        _base_wind(i, t, woff, wmode, wconst, wmean, samples, wrows, wdt, w)
        if shear_on:  # WindShear.increment
            f = _log_factor(zi[shear_h] - shear_slope[i] * zi[shear_x]) - 1.0
            for c in range(3):
                w[c] = w[c] + shear_mean[i, c] * f
        _a310_runway_rates(zi[:n], u, w[0], w[1], w[2], P[i], A, trig, dx)
        airless[i] = not bad and not math.isfinite(dx[0])  # no airspeed: the numpy model raises there
        for k in range(n):
            zd[i, k] = dx[k]
        # the reference model and the output-error integrals: ẋ_m = A_m x_m + B_m r, ė = y − (C_m x_m + D_m r)
        for j in range(nm):
            zd[i, n + m + j] = _two_products(Am, Bm, j, zi, n + m, r)
        for j in range(ny):
            de[j] = zi[yi[j]] - _two_products(Cm, Dm, j, zi, n + m, r)
        if aw == 1:  # clamping: an integral frozen while it pushes a limited input further
            for j in range(ny):
                stop = False
                for c in range(m):
                    push = K[c, nts + nm + j] * de[j]
                    if (ucmd[i, c] > hi[c] and push > 0) or (ucmd[i, c] < lo[c] and push < 0):
                        stop = True
                if stop:
                    de[j] = 0.0
                    if keep_frozen:
                        frozen[i, j] = True
        elif aw == 2:  # back-calculation: the integrals that undo the excess, in tracking_time_s
            anyx = False
            for c in range(m):
                ex[c] = _clip(ucmd[i, c], lo[c], hi[c]) - ucmd[i, c]
                if ex[c] != 0.0:
                    anyx = True
            if anyx:
                for c in range(m):
                    for j in range(ny):
                        Aw[c, j] = K[c, nts + nm + j]
                solved = False
                if m == 2 and ny == 2:  # batch._least_squares_rows: Cramer's rule away from round-off
                    a0, c0, d0, e0 = Aw[0, 0], Aw[0, 1], Aw[1, 0], Aw[1, 1]
                    det = a0 * e0 - c0 * d0
                    if abs(det) > 1e-10 * (a0 * a0 + c0 * c0 + d0 * d0 + e0 * e0):
                        de[0] = de[0] + (e0 * ex[0] - c0 * ex[1]) / det / tt
                        de[1] = de[1] + (a0 * ex[1] - d0 * ex[0]) / det / tt
                        solved = True
                if not solved and m == ny:  # square: the solution itself where the system is well conditioned
                    solved = _solve_square(Aw, ex, sol, lu)
                    if solved:
                        for j in range(ny):
                            de[j] = de[j] + sol[j] / tt
                if not solved:
                    lsq = np.linalg.lstsq(Aw, ex, rcond=_EPS * max(m, ny))[0]
                    for j in range(ny):
                        de[j] = de[j] + lsq[j] / tt
                if keep_frozen:
                    _acted_on(Aw, ex, frozen[i])
        for j in range(ny):
            zd[i, n + m + nm + j] = de[j]
        if ne > 0:  # Estimator.derivative: Σβ(A(x̂ − x0) + B(u − u0) + L(y − C x̂)), u the command within its limits
            for a in range(ne):
                _blend_row(beta, eA, a, Ab[a])
                _blend_row(beta, eB, a, Bb[a])
                _blend_row(beta, eL, a, Lb[a])
            for c in range(npm):
                innov[c] = xs[emi[c]] - zi[eoff + emi[c]]
            for a in range(ne):
                acc = 0.0
                for b in range(ne):
                    acc += Ab[a, b] * (zi[eoff + b] - x0[i, b])
                acc2 = 0.0
                for c in range(m):
                    acc2 += Bb[a, c] * (_clip(ucmd[i, c], lo[c], hi[c]) - u0[i, c])
                acc3 = 0.0
                for c in range(npm):
                    acc3 += Lb[a, c] * innov[c]
                zd[i, eoff + a] = (acc + acc2) + acc3
        for k in range(ny):
            rr[i, k] = r[k]
        outside[i] = out
        if bad:
            for k in range(nz):
                zd[i, k] = np.nan
            for c in range(m):
                ucmd[i, c] = np.nan


@numba.njit(cache=True)
def _blend_row(beta, M, a, out):
    """out[c] = Σ_q β_q M[q, a, c], summed rule by rule (np.einsum("ri,ijk->rjk") of one row)."""
    for c in range(M.shape[2]):
        acc = 0.0
        for q in range(beta.size):
            acc += beta[q] * M[q, a, c]
        out[c] = acc


def _rows_of(R: int):
    """rows(a, shape): ``a`` broadcast to (R,) + shape, contiguous floats (a kernel's per-run rows)."""
    def rows(a, shape=()) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, float), (R,) + shape))

    return rows


class _KernelLoop(ClosedLoop):
    """What both compiled loops share: their per-run rows (``k_rows``, indexed by :meth:`take`), the
    same-for-every-run data (``k_fixed``), and the packing of the plant, the wind's base and the
    actuators."""

    def _pack_common(self, guidance_fields: tuple[str, ...]) -> tuple[dict, dict]:
        plant, wind = self.plant.model, self.wind
        R = self.z0.shape[0]
        rows = _rows_of(R)
        base = None if wind is None else wind.base
        field = base if isinstance(base, Turbulence) else None
        wmode = 0 if base is None else 2 if field is not None else 1
        none3 = np.zeros((R, 3))
        k_rows = {
            "P": np.ascontiguousarray(plant.parameters_of_runs(R, PLANT_FIELDS)),
            "G": np.ascontiguousarray(self.reference.as_rows(R, guidance_fields)),
            "wconst": rows(base, (3,)) if wmode == 1 else none3,
            "wmean": rows(field.mean_ned_m_s, (3,)) if wmode == 2 else none3,
            "wrows": (np.ascontiguousarray(np.broadcast_to(field.series(), (R,))).astype(np.int64) if wmode == 2
                      else np.zeros(R, dtype=np.int64))}
        act = self.act.as_arrays()
        k_fixed = {
            "A": np.array([float(getattr(plant.full.params.aero, f)) for f in AERO_FIELDS]), "wmode": wmode,
            "samples": field.samples if wmode == 2 else np.zeros((1, 2, 3)),
            "wdt": float(field.dt_s) if wmode == 2 else 1.0,
            "inv_tau": np.asarray(act["inv_tau"], float), "direct": np.asarray(act["direct"], bool),
            "rate_lim": np.asarray(act["rate"], float)}
        return k_rows, k_fixed

    def take(self, idx: np.ndarray) -> _KernelLoop:
        """:meth:`ClosedLoop.take` with the kernel's per-run rows indexed too."""
        idx = np.asarray(idx)
        new = super().take(idx)
        new.k_rows = {k: v[idx] for k, v in self.k_rows.items()}
        new._kargs = None
        return new

    def describe_rhs(self) -> str:
        return "compiled (numba)"


class CompiledLandingLoop(_KernelLoop):
    """:class:`~tsdesign.sim.loop.ClosedLoop` of a 6-DOF landing batch whose evaluation is the
    compiled :func:`_rhs_rows` (module docstring); everything else (limits, trims, ``take``, the
    blocks the steppers read) is the numpy loop's.  Build it by :func:`landing_loop`."""

    def pack(self) -> None:
        """The kernel's data from the blocks' public packing: ``k_rows``, one row per run (indexed
        by :meth:`take`), and ``k_fixed``, the same for every run."""
        law, wind = self.law, self.wind
        prem, ts, d = law.premises, law.ts, law.design  # d: a PDC Design or a VertexBlend
        R = self.z0.shape[0]
        rows = _rows_of(R)
        common_rows, common_fixed = self._pack_common(GUIDANCE_FIELDS)
        sh = None if wind is None else wind.increment
        none3 = np.zeros((R, 3))
        if prem is None:
            names = ts.state_names
            pidx = np.array([names.index(s) for s in ts.premise_states], dtype=np.int64)
            body = np.zeros((0, 2), dtype=np.int64)
            att, ph, pw = np.array([-1, 0, -1], dtype=np.int64), -1, none3
        else:
            lay = prem.layout()
            pidx = np.array(lay["index"], dtype=np.int64)
            body = np.array(lay["body"], dtype=np.int64).reshape(-1, 2)
            att = np.array([-1 if a is None else a for a in lay["attitude"]], dtype=np.int64)
            ph = -1 if lay["height"] is None else lay["height"]
            pw = rows(np.atleast_2d(prem.wind), (3,))
        lo, hi = ts.validity_box()
        modes = ts.modes
        self.k_rows = {
            **common_rows,
            "shear_mean": rows(sh.mean, (3,)) if sh is not None else none3,
            "shear_slope": rows(sh.slope) if sh is not None else np.zeros(R),
            "prem_wind": pw, "x0": rows(law.offset.x0, law.offset.x0.shape[1:]),
            "u0": rows(law.offset.u0, law.offset.u0.shape[1:])}
        flat = np.concatenate([np.stack(d.K).reshape(len(d.K), -1), np.stack(d.N).reshape(len(d.N), -1)], axis=1)
        self.k_fixed = {
            **common_fixed, "shear_on": sh is not None,
            "shear_h": sh.h_index if sh is not None else 0, "shear_x": sh.x_index if sh is not None else 0,
            "pidx": pidx, "body_col": np.ascontiguousarray(body[:, 0]), "body_k": np.ascontiguousarray(body[:, 1]),
            "att": att, "prem_h": ph,
            # the premises' attitude is the plant's (z columns 6-8): the kernel reuses its cosines and sines
            "prem_shared": bool(np.all(att >= 0) and [int(self.ti[a]) for a in att] == [6, 7, 8]),
            "tslo": np.asarray(lo, float), "tshi": np.asarray(hi, float),
            "grid": np.concatenate([md.grid for md in modes]),
            "goff": np.cumsum([0] + [md.grid.size for md in modes]).astype(np.int64),
            "vals": np.concatenate([md.values.ravel() for md in modes]),
            "voff": np.cumsum([0] + [md.values.size for md in modes]).astype(np.int64),
            "rk": np.array([md.values.shape[1] for md in modes], dtype=np.int64),
            "flat": np.ascontiguousarray(flat), "nrules": flat.shape[0]}
        est = self.estimator  # the observer block (sim/estimator.py): its model, gains and what the law reads
        if est is None:
            self.k_fixed.update(ne=0, eA=np.zeros((1, 0, 0)), eB=np.zeros((1, 0, self.m)), eL=np.zeros((1, 0, 0)),
                                emi=np.zeros(0, dtype=np.int64), efeed=np.zeros(0, dtype=np.bool_))
        else:
            mi = np.array([ts.state_names.index(s) for s in est.measured], dtype=np.int64)
            feed = np.zeros(est.n, dtype=np.bool_)
            if est.observer.law_reads == "measured":
                feed[mi] = True
            self.k_fixed.update(ne=int(est.n), eA=np.ascontiguousarray(est.A, float),
                                eB=np.ascontiguousarray(est.B, float), eL=np.ascontiguousarray(est.L, float),
                                emi=mi, efeed=feed)
        self._kargs = None

    def _kernel_args(self) -> tuple:
        """The kernel's arguments after the wind offset, in its order, built once per instance."""
        r, f = self.k_rows, self.k_fixed
        return (self.n, self.m, self.nm, self.ny, self.nts, self.ti, self.yi, self.lo, self.hi, r["x0"], r["u0"],
                self.xm0, self.y0, self.Am, self.Bm, self.Cm, self.Dm, ANTI_WINDUP_CODES[self.anti_windup],
                float(self.tt), f["inv_tau"], f["direct"], f["rate_lim"], r["P"], f["A"], f["wmode"], r["wconst"],
                r["wmean"], f["samples"], r["wrows"], f["wdt"], f["shear_on"], r["shear_mean"], r["shear_slope"],
                f["shear_h"], f["shear_x"], r["G"], f["pidx"], f["body_col"], f["body_k"], f["att"], f["prem_h"],
                r["prem_wind"], f["prem_shared"], f["tslo"], f["tshi"], f["grid"], f["goff"], f["vals"], f["voff"],
                f["rk"], f["nrules"], f["flat"], f["ne"], f["eA"], f["eB"], f["eL"], f["emi"], f["efeed"])

    def evaluate(self, t, z, *, free: bool = False, wind_offset: np.ndarray | None = None, held=None,
                 frozen: bool = False) -> Evaluation:
        """:meth:`ClosedLoop.evaluate` by the compiled kernel (continuous laws; K, β and p are not
        returned: the steppers of a landing batch do not read them)."""
        if held is not None:
            raise ValueError("the compiled landing loop evaluates continuous laws only")
        R, nz = z.shape
        zd, ucmd = np.empty((R, nz)), np.empty((R, self.m))
        rr, outside = np.empty((R, self.ny)), np.empty(R, dtype=np.bool_)
        fro, airless = np.zeros((R if frozen else 0, self.ny), dtype=np.bool_), np.empty(R, dtype=np.bool_)
        woff = _NO_OFFSET if wind_offset is None else np.ascontiguousarray(wind_offset, dtype=float)
        args = self.__dict__.get("_kargs")
        if args is None:
            args = self._kargs = self._kernel_args()
        _rhs_rows(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(z, dtype=float), self.z0, bool(free),
                  woff, *args, zd, ucmd, rr, outside, fro, airless)
        left = None
        if airless.any():  # the numpy model's own words for the rows it cannot evaluate
            rows = np.flatnonzero(airless)
            sub = ClosedLoop.evaluate(self.take(rows), t[rows], z[rows], free=free,
                                      wind_offset=None if wind_offset is None else wind_offset[rows])
            left = [None] * R
            for j, i in enumerate(rows):
                left[i] = None if sub.left is None else sub.left[j]
        return Evaluation(zd, ucmd, rr, None, outside, None, None, fro if frozen else None, left)


_NO_OFFSET = np.zeros((0, 3))


def _plant_not_covered(loop: ClosedLoop) -> str | None:
    """Why the plant, the guidance or the wind's base keep ``loop`` off both kernels, or None."""
    plant = loop.plant.model
    full = getattr(plant, "full", None)
    if (full is None or not hasattr(plant, "parameters_of_runs") or full.attitude != "euler"
            or full.aero_axes != "stability"
            or tuple(loop.plant.state_names) != ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y", "x")):
        return "the plant is not the A310's 6-DOF runway-frame model in Euler attitude"
    if not isinstance(loop.reference, RunwayPath):
        return "the guidance is not the runway path"
    wind = loop.wind
    base = None if wind is None else wind.base
    if not (base is None or isinstance(base, Turbulence) and base.columns is None
            or not callable(base) and np.shape(base)[-1] == 3):
        return "the wind is not a constant or a turbulent field of the three NED components"
    return None


def _not_covered(loop: ClosedLoop) -> str | None:
    """Why the kernel does not cover ``loop`` (module docstring), or None when it does."""
    law = loop.law
    why = _plant_not_covered(loop)
    if why is not None:
        return why
    if loop.sensor is not None:
        return "the law reads a sensor (ILS) block"
    wind = loop.wind
    if wind is not None and wind.increment is not None and not (
            isinstance(wind.increment, WindShear) and np.shape(wind.increment.mean)[-1] == 3):
        return "the wind's increment is not the logarithmic shear of the three components"
    if not isinstance(law, PDCLaw) or not isinstance(law.offset, FixedOffsets):
        return "the law is not a PDC blend with fixed offsets"
    ts, design = law.ts, law.design
    if not ts.modes or ts.premise_states is None or getattr(design, "F", None) is not None:
        return "the law has no premises to weigh, a premise map that is not states, or is non-PDC (F(β)X(β)⁻¹)"
    if not (isinstance(getattr(design, "K", None), list) and isinstance(getattr(design, "N", None), list)):
        return "the law's gains are not rule matrices K_j, N_j"
    if law.premises is not None and not isinstance(law.premises, AirRelativePremises):
        return "the premises are neither states nor air-relative body velocities"
    return None


class CompiledBaselineLoop(_KernelLoop):
    """:class:`~tsdesign.sim.loop.ClosedLoop` of a landing batch flown by the benchmark's baseline
    (:class:`~.calc_baseline.CalcBaselineLaw`) whose evaluation is the compiled :func:`_baseline_rows`
    (ClosedLoop's equations for a law with states of its own): the A310 6-DOF model, the mean wind
    (constant or the run's field) with the benchmark's build-up, the ILS receiver (its noise, LOC
    bias and calibration) or the true positions, the runway path with the build-up, the law, the
    actuators, the reference model and the output-error integrals.  Build it by :func:`landing_loop`."""

    def pack(self) -> None:
        """The kernel's data from the blocks' public packing (as :meth:`CompiledLandingLoop.pack`)."""
        law, wind, ils = self.law, self.wind, self.sensor
        R = self.z0.shape[0]
        rows = _rows_of(R)
        common_rows, common_fixed = self._pack_common(GUIDANCE_FIELDS + BUILD_UP_FIELDS)
        bu = None if wind is None else wind.increment
        lr = law.as_rows()
        none3 = np.zeros((R, 3))
        self.k_rows = {
            **common_rows,
            "bu_mean": rows(bu.mean, (3,)) if bu is not None else none3,
            "bu_slope": rows(bu.slope) if bu is not None else np.zeros(R),
            "bu_htd": rows(bu.h_td) if bu is not None else np.zeros(R),
            "bu_start": rows(bu.start) if bu is not None else np.ones(R),
            "I": (np.ascontiguousarray(np.stack([np.broadcast_to(np.asarray(getattr(ils, k), float), (R,))
                                                 for k in ILS_FIELDS], axis=1)) if ils is not None
                  else np.zeros((R, len(ILS_FIELDS)))),
            "nrows": (np.ascontiguousarray(np.broadcast_to(ils.series(), (R,))).astype(np.int64) if ils is not None
                      else np.zeros(R, dtype=np.int64)),
            "law": rows(lr["rows"], (6,)), "xt": rows(lr["x_trim"], (self.n,)), "ut": rows(lr["u_trim"], (self.m,))}
        # each run's two constant tangents, by math.tan as the kernel had computed them at every evaluation:
        # tan(-glide slope) of the guidance and tan(|glide slope|) of the ILS receiver
        G, ils_gs = self.k_rows["G"], self.k_rows["I"][:, 1]
        self.k_rows["tans"] = np.array([[math.tan(-float(G[i, 1])), math.tan(abs(float(ils_gs[i])))]
                                        for i in range(R)]).reshape(R, 2)
        self.k_fixed = {
            **common_fixed, "bu_on": bu is not None,
            "ils_on": ils is not None,
            "noise": np.ascontiguousarray(ils.noise_ua, dtype=float) if ils is not None else np.zeros((1, 2, 2)),
            "ndt": float(ils.dt_s) if ils is not None else 1.0,
            "klon": np.ascontiguousarray(lr["K_LON"], float), "hlon": np.ascontiguousarray(lr["H_LON"], float),
            "klat": np.ascontiguousarray(lr["K_LAT"], float), "hlat": np.ascontiguousarray(lr["H_LAT"], float),
            "cg": np.asarray(lr["constants"], float), "hold_mode": FLARE_HOLD_CODES[lr["flare_holds"]]}
        self._kargs = None

    def _kernel_args(self) -> tuple:
        r, f = self.k_rows, self.k_fixed
        return (self.n, self.m, self.nm, self.ny, self.yi, self.lo, self.hi, self.Am, self.Bm, self.Cm, self.Dm,
                f["inv_tau"], f["direct"], f["rate_lim"], r["P"], f["A"], f["wmode"], r["wconst"], r["wmean"],
                f["samples"], r["wrows"], f["wdt"], f["bu_on"], r["bu_mean"], r["bu_slope"], r["bu_htd"],
                r["bu_start"], r["G"], r["tans"], f["ils_on"], r["I"], f["noise"], r["nrows"], f["ndt"], r["law"],
                r["xt"], r["ut"], f["klon"], f["hlon"], f["klat"], f["hlat"], f["cg"], f["hold_mode"])

    def evaluate(self, t, z, *, free: bool = False, wind_offset: np.ndarray | None = None, held=None,
                 frozen: bool = False) -> Evaluation:
        """:meth:`ClosedLoop.evaluate` by the compiled kernel (the law runs continuously)."""
        if held is not None:
            raise ValueError("the compiled landing loop evaluates continuous laws only")
        R, nz = z.shape
        zd, ucmd = np.empty((R, nz)), np.empty((R, self.m))
        rr, airless = np.empty((R, self.ny)), np.empty(R, dtype=np.bool_)
        woff = _NO_OFFSET if wind_offset is None else np.ascontiguousarray(wind_offset, dtype=float)
        args = self.__dict__.get("_kargs")
        if args is None:
            args = self._kargs = self._kernel_args()
        _baseline_rows(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(z, dtype=float), self.z0,
                       bool(free), woff, *args, zd, ucmd, rr, airless, np.ones(R, dtype=np.bool_))
        left = None
        if airless.any():  # the numpy model's own words for the rows it cannot evaluate
            rows = np.flatnonzero(airless)
            left = [None] * R
            for i in rows:
                left[i] = AIRLESS
        fro = np.zeros((R, self.ny), dtype=bool) if frozen else None
        u = None if free else z[:, self.n:self.n + self.m].copy()
        return Evaluation(zd, ucmd, rr, None, np.zeros(R, dtype=bool), None, None, fro, left, u)


    def fuses(self, method: str) -> bool:
        """Whether :meth:`fused_substeps` runs ``method`` (the steppers' ``fused`` name)."""
        return method == "rk4"

    def fused_substeps(self, method: str, t0: float, h: np.ndarray, z: np.ndarray, sub: np.ndarray,
                       active: np.ndarray, k1: np.ndarray) -> tuple[np.ndarray, list[int]] | None:
        """One output interval's substeps of ``method`` for every row in one compiled call
        (:func:`_baseline_rk4`: the arithmetic of :func:`tsdesign.sim.steppers.rk4.rk4_step` and
        :meth:`~tsdesign.sim.steppers.base.ExplicitStepper.advance`, operation for operation), or
        None for a method it does not fuse.  Returns the states and the rows whose plant could not
        be evaluated at a stage they advanced through (the stepper stops them)."""
        if not self.fuses(method):
            return None
        args = self.__dict__.get("_kargs")
        if args is None:
            args = self._kargs = self._kernel_args()
        out = np.array(z, dtype=float, order="C", copy=True)
        left = np.zeros(z.shape[0], dtype=np.bool_)
        _baseline_rk4(float(t0), np.ascontiguousarray(h, dtype=float), out, np.ascontiguousarray(sub, dtype=np.int64),
                      np.ascontiguousarray(active, dtype=np.bool_), np.ascontiguousarray(k1, dtype=float), self.z0,
                      _NO_OFFSET, args, left)
        return out, [int(i) for i in np.flatnonzero(left)]


@numba.njit(cache=True)
def _baseline_rk4(t0, h, z, sub, active, k1_0, z0, woff, args, left):
    """The substeps of ExplicitStepper.advance with rk4_step, in place on ``z`` (R, nz): for
    q < max(sub[active]), the rows with active & q < sub advance by classical RK4 from the stage
    times t0 + q·h (only they are evaluated; the others keep their state, as the numpy step's
    masked update leaves them); ``left`` marks the advancing rows with no airspeed at a stage."""
    R, nz = z.shape
    m, ny = args[1], args[3]
    k1, k2, k3, k4 = np.empty((R, nz)), np.empty((R, nz)), np.empty((R, nz)), np.empty((R, nz))
    xs = np.empty((R, nz))
    tq, ts = np.empty(R), np.empty(R)
    ucmd, rr, airless = np.empty((R, m)), np.empty((R, ny)), np.empty(R, dtype=np.bool_)
    go = np.empty(R, dtype=np.bool_)
    nsub = 0
    for i in range(R):
        if active[i] and sub[i] > nsub:
            nsub = sub[i]
    for q in range(nsub):
        for i in range(R):
            go[i] = active[i] and q < sub[i]
            tq[i] = t0 + q * h[i]
        if q == 0:
            for i in range(R):
                for j in range(nz):
                    k1[i, j] = k1_0[i, j]
        else:
            _baseline_rows(tq, z, z0, False, woff, *args, k1, ucmd, rr, airless, go)
            for i in range(R):
                left[i] = left[i] or (go[i] and airless[i])
        for i in range(R):  # x + 0.5 * hx * k1 at t + 0.5 * h
            ts[i] = tq[i] + 0.5 * h[i]
            a = 0.5 * h[i]
            for j in range(nz):
                xs[i, j] = z[i, j] + a * k1[i, j]
        _baseline_rows(ts, xs, z0, False, woff, *args, k2, ucmd, rr, airless, go)
        for i in range(R):
            left[i] = left[i] or (go[i] and airless[i])
            a = 0.5 * h[i]
            for j in range(nz):
                xs[i, j] = z[i, j] + a * k2[i, j]
        _baseline_rows(ts, xs, z0, False, woff, *args, k3, ucmd, rr, airless, go)
        for i in range(R):  # x + hx * k3 at t + h
            left[i] = left[i] or (go[i] and airless[i])
            ts[i] = tq[i] + h[i]
            for j in range(nz):
                xs[i, j] = z[i, j] + h[i] * k3[i, j]
        _baseline_rows(ts, xs, z0, False, woff, *args, k4, ucmd, rr, airless, go)
        for i in range(R):  # x + hx * (k1 + 2 k2 + 2 k3 + k4) / 6 where the row advances
            left[i] = left[i] or (go[i] and airless[i])
            if go[i]:
                for j in range(nz):
                    z[i, j] = z[i, j] + h[i] * (k1[i, j] + 2.0 * k2[i, j] + 2.0 * k3[i, j] + k4[i, j]) / 6.0


def _baseline_not_covered(loop: ClosedLoop) -> str | None:
    """Why :class:`CompiledBaselineLoop` does not cover ``loop`` (a baseline's), or None when it does."""
    from .calc_baseline import CalcBaselineLaw
    from .ils import ILSReceiver

    law = loop.law
    if not isinstance(law, CalcBaselineLaw):
        return "the law is not the benchmark's baseline"
    if isinstance(loop.reference, RunwayPath) and np.any(np.asarray(loop.reference.wind_shear)):
        return "the guidance follows the logarithmic profile"
    if loop.sensor is not None and not (isinstance(loop.sensor, ILSReceiver) and loop.sensor.y_index == 10
                                        and loop.sensor.h_index == 9 and loop.sensor.x_index == 11
                                        and loop.sensor.senses_h):
        return "the sensor block is not the ILS receiver of the runway-frame states"
    if law.ils is not loop.sensor or law.path is not loop.reference:
        return "the law reads another ILS receiver or glide path than the loop's"
    wind = loop.wind
    if wind is not None and wind.increment is not None and not (
            isinstance(wind.increment, CalcBuildUp) and np.shape(wind.increment.mean)[-1] == 3):
        return "the wind's increment is not the benchmark's build-up of the three components"
    return None


def landing_loop(loop: ClosedLoop) -> ClosedLoop:
    """``loop`` evaluated by the compiled kernel where it covers it (module docstring): a
    :class:`CompiledLandingLoop` of the same blocks; otherwise ``loop`` itself, whose record
    then says which block keeps it on numpy."""
    from .calc_baseline import CalcBaselineLaw

    why = _not_covered(loop)
    cls = CompiledLandingLoop
    if isinstance(loop.law, CalcBaselineLaw):
        why = _plant_not_covered(loop) or _baseline_not_covered(loop)
        cls = CompiledBaselineLoop
    if why is not None:
        loop.rhs_note = f"numpy (not compiled: {why})"
        return loop
    new = object.__new__(cls)
    new.__dict__.update(loop.__dict__)
    new._tiled = {}
    new.pack()
    return new


# -- the benchmark's protocol with its baseline autoland -------------------------------------------------------
# (a law with states of its own, calc_baseline.CalcBaselineLaw, read through the ILS receiver, in the mean wind's
# build-up: ClosedLoop._dynamic's equations)

# the guidance's fields per run for the build-up (RunwayPath), after GUIDANCE_FIELDS
BUILD_UP_FIELDS = ("build_up", "build_up_start_m", "build_up_north_m_s", "build_up_east_m_s", "build_up_cos_theta",
                   "build_up_airspeed_m_s")
# the ILS receiver's numbers per run (ils.ILSReceiver: its fields and the sensitivities it derives), in this order
ILS_FIELDS = ("aim_point_m", "glide_slope_rad", "touchdown_cg_height_m", "flare_height_m", "runway_slope",
              "localizer_x_m", "reference_height_m", "localizer_sensitivity_ua_per_rad",
              "glide_slope_sensitivity_ua_per_rad")
FLARE_HOLD_CODES = {"commands": 0, "outputs": 1}


@numba.njit(cache=True)
def _path_references(t, xs, G, slope, trig, r):
    """RunwayPath.__call__ of one run at the sensed state xs without the log shear, with the benchmark's
    build-up (G: GUIDANCE_FIELDS then BUILD_UP_FIELDS; ``slope`` = tan(-glide slope)): r (4,) = (u, h, y, ψ)
    references."""
    crab, dh = G[13], G[14]
    bu, h0, bn, be, bct, bva = G[15] != 0.0, G[16], G[17], G[18], G[19], G[20]
    h, xpos = xs[9], xs[11]
    r11, r12, r13 = _dcm(trig[0], trig[1], trig[2], trig[3], trig[4], trig[5])[:3]
    vg = r11 * xs[0] + r12 * xs[1] + r13 * xs[2]
    r_u, r_h, above = _glide_references(t, h, xpos, vg, G, slope)
    if bu:  # guidance._build_up_crab
        s = min(1.0, ((above - h0) / (h0 - 15.0)) ** 2)
        wn = bn * (1.6 - 0.6 * s)
        we = be * s
        sp = -we / bva
        body = bct * (math.sqrt(1.0 - sp * sp) * wn + sp * we)
        r_u = r_u + (body - bct * 1.6 * bn)
        crab = math.asin(sp)
    frac = _clip(2.0 * above / dh - 1.0, 0.0, 1.0) if dh > 0 else 1.0
    r[0] = r_u
    r[1] = r_h
    r[2] = 0.0 * h
    r[3] = crab * frac


@numba.njit(cache=True)
def _inner_loop(c0, c1, H, v, K):
    """One of the baseline's inner loops, (B2) or (B4): H (c0, c1) + K v, two outputs."""
    k0 = 0.0
    k1 = 0.0
    for j in range(v.size):
        k0 += v[j] * K[0, j]
        k1 += v[j] * K[1, j]
    return (c0 * H[0, 0] + c1 * H[0, 1]) + k0, (c0 * H[1, 0] + c1 * H[1, 1]) + k1


@numba.njit(cache=True)
def _baseline_rows(t, z, z0, free, woff, n, m, nm, ny, yi, lo_all, hi_all, Am, Bm, Cm, Dm, inv_tau, direct, rate_lim,
                   P, A, wmode, wconst, wmean, samples, wrows, wdt, bu_on, bu_mean, bu_slope, bu_htd, bu_start, G,
                   tans, ils_on, I, noise, nrows, ndt, law, xt, ut, klon, hlon, klat, hlat, cg, hold_mode,
                   zd, ucmd, rr, airless, mask):
    """The loop's ż (``zd``), the law's commands, the references and the rows without airspeed of
    the rows i with ``mask[i]`` (the others' outputs are left as they are)."""
    R, nz = z.shape
    zi = np.empty(nz)
    xs = np.empty(n)
    trig = np.empty(6)
    r = np.empty(ny)
    u = np.empty(m)
    lo = np.empty(m)
    hi = np.empty(m)
    dx = np.empty(n)
    w = np.empty(3)
    lon_in = np.empty(6)
    lat_in = np.empty(6)
    cmd = np.empty(4)
    nn = noise.shape[1]
    for i in range(R):
        if not mask[i]:
            continue
        bad = _row_start(i, z, z0, free, lo_all, hi_all, zi, lo, hi, trig)
        cf, sf, ct, st, cp, sp = trig[0], trig[1], trig[2], trig[3], trig[4], trig[5]
        r11, r12, r13, r21, r22, r23, r31, r32, r33 = _dcm(cf, sf, ct, st, cp, sp)
        # the wind (Wind.at): the mean or the run's field, the offset, the build-up's increment (CalcBuildUp)
        _base_wind(i, t, woff, wmode, wconst, wmean, samples, wrows, wdt, w)
        if bu_on:
            h0 = bu_start[i]
            sb = min(1.0, ((zi[9] - bu_slope[i] * zi[11] - bu_htd[i] - h0) / (h0 - CALC_FULL_HEIGHT_M)) ** 2)
            w[0] = w[0] + bu_mean[i, 0] * (CALC_START_FACTOR - 1.0) * (1.0 - sb)
            w[1] = w[1] + bu_mean[i, 1] * (sb - 1.0)
            w[2] = w[2] + 0.0
        # the plant at the actuators' positions (lagged actuators: the plant receives them)
        for c in range(m):
            u[c] = zi[n + c]
        va = _a310_runway_rates(zi[:n], u, w[0], w[1], w[2], P[i], A, trig, dx)
        airless[i] = not bad and not math.isfinite(dx[0])
        # the ILS receiver (ILSReceiver.currents_ua, __call__, deviations_m) or the true deviations
        for k in range(n):
            xs[k] = zi[k]
        h, yy, xp = zi[9], zi[10], zi[11]
        if ils_on:
            aim, gs, tdh, fh, rs, locx, refh, SL, SG = (I[i, 0], I[i, 1], I[i, 2], I[i, 3], I[i, 4], I[i, 5],
                                                        I[i, 6], I[i, 7], I[i, 8])
            s = min(max(t[i] / ndt, 0.0), nn - 1.0)
            kc = min(int(math.floor(s + 1e-9)), nn - 2)
            a = min(max(s - kc, 0.0), 1.0)
            row = nrows[i]
            n0 = (1.0 - a) * noise[row, kc, 0] + a * noise[row, kc + 1, 0]
            n1 = (1.0 - a) * noise[row, kc, 1] + a * noise[row, kc + 1, 1]
            gsa = abs(gs)
            i_g = SG * (math.atan2(h - refh, aim - xp) - gsa) + n1
            i_l = SL * math.atan2(yy, locx - xp) + n0
            d_g = aim - xp
            tan_g = math.tan(gsa + i_g / SG)  # the sensed glide angle's tangent (read twice)
            h_gs = refh + d_g * tan_g
            above = h - tdh - rs * xp
            wgt = _clip((above - fh) / fh, 0.0, 1.0) * (1.0 if d_g > 1.0 else 0.0)
            xs[9] = h + wgt * (h_gs - h)
            dy = (locx - xp) * math.tan(i_l / SL)
            xs[10] = dy
            dz = (aim - xp) * (tan_g - tans[i, 1])
        else:
            dy = yy
            dz = h - (G[i, 3] + G[i, 8] * G[i, 2] + (G[i, 2] - xp) * tans[i, 0])
        _path_references(t[i], xs, G[i], tans[i, 0], trig, r)
        # the law ([CALC] section 5, CalcBaselineLaw.evaluate)
        p, q, rq, phi, psi = zi[3], zi[4], zi[5], zi[6], zi[8]
        ub, vb, wb = zi[0], zi[1], zi[2]
        va0, nz0, ny0, vz0, vcr, g = law[i, 0], law[i, 1], law[i, 2], law[i, 3], law[i, 4], law[i, 5]
        nyl = cg[10] * ((dx[1] + rq * ub - p * wb) / g - sf * ct)
        nzl = -((dx[2] + p * vb - q * ub) / g - cf * ct)
        vz = dx[9]
        vgl = math.hypot(dx[11], dx[10])
        chi = math.atan2(dx[10], dx[11])
        d_vc = vcr * (va - va0)  # the plant's airspeed, the same wind
        d_vz = vz - vz0
        gx, gz, slope = P[i, 9], P[i, 10], P[i, 15]
        hlg = -(-zi[9] + r31 * gx + r33 * gz) - slope * (zi[11] + r11 * gx + r13 * gz)
        c0 = n + m + nm + ny
        hold_a, hold_b = zi[c0 + 4], zi[c0 + 5]
        flare = hlg <= cg[7]
        vz_c_live = -cg[0] * _clip(dz, -cg[1], cg[1])
        vz_c = (hold_a if flare else vz_c_live) if hold_mode == 0 else vz_c_live
        vc_c = 0.0 * vz_c
        e_c, e_z = vc_c - d_vc, vz_c - d_vz
        lon_in[0], lon_in[1], lon_in[2], lon_in[3] = zi[c0], zi[c0 + 1], d_vc, d_vz
        lon_in[4], lon_in[5] = q - xt[i, 4], nzl - nz0
        lon0, lon1 = _inner_loop(vc_c, vz_c, hlon, lon_in, klon)
        flare_de = cg[4] * (vz + cg[5])
        if hold_mode == 0:
            epr = hold_b if flare else lon0
            de = lon1 + (flare_de if flare else 0.0)
            tr_a, tr_b = vz_c_live, lon0
            stop = False
        else:
            epr = hold_a if flare else lon0
            de = hold_b + flare_de if flare else lon1
            tr_a, tr_b = lon0, lon1
            stop = flare
        decrab = hlg <= cg[8]
        phi_c = 0.0 if decrab else -(cg[2] * dy + cg[3] * vgl * chi)
        ny_c = cg[6] * psi if decrab else 0.0
        d_ny, d_phi = nyl - ny0, phi - xt[i, 6]
        lat_in[0], lat_in[1], lat_in[2] = zi[c0 + 2], zi[c0 + 3], d_ny
        lat_in[3], lat_in[4], lat_in[5] = p - xt[i, 3], rq - xt[i, 5], d_phi
        lat0, lat1 = _inner_loop(ny_c, phi_c, hlat, lat_in, klat)
        cmd[0], cmd[1], cmd[2], cmd[3] = epr, lat0, de, lat1
        for c in range(m):
            ucmd[i, c] = ut[i, c] + cmd[c]
        # the actuators (ActuatorSet.output_and_rates at the command within the position limits)
        for c in range(m):
            rate = (_clip(ucmd[i, c], lo[c], hi[c]) - zi[n + c]) * inv_tau[c]
            zd[i, n + c] = min(max(rate, -rate_lim[c]), rate_lim[c])
        for k in range(n):
            zd[i, k] = dx[k]
        # the reference model and the output-error integrals at the sensed state (the baseline does not read them)
        for j in range(nm):
            zd[i, n + m + j] = _two_products(Am, Bm, j, zi, n + m, r)
        for j in range(ny):
            zd[i, n + m + nm + j] = xs[yi[j]] - _two_products(Cm, Dm, j, zi, n + m, r)
        # the law's states: its integrators and its two track-and-holds
        zd[i, c0] = 0.0 if stop else e_c
        zd[i, c0 + 1] = 0.0 if stop else e_z
        zd[i, c0 + 2] = ny_c - d_ny
        zd[i, c0 + 3] = phi_c - d_phi
        zd[i, c0 + 4] = 0.0 if flare else (tr_a - hold_a) / cg[9]
        zd[i, c0 + 5] = 0.0 if flare else (tr_b - hold_b) / cg[9]
        for k in range(ny):
            rr[i, k] = r[k]
        if bad:
            for k in range(nz):
                zd[i, k] = np.nan
            for c in range(m):
                ucmd[i, c] = np.nan
