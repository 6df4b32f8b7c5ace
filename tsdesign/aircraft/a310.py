"""The A310 6-DOF plant of the ONERA landing benchmark, [B24] eqs. (2)-(18).

(Over 400 lines on purpose: eqs. (2)-(18) and the trim of one aircraft, each
beside its equation number.)

Equations only; every number comes from ``models/a310.toml`` through
:class:`~tsdesign.aircraft.a310_data.A310Parameters`.  Corrections to the
printed equations (where the benchmark's toolbox, Biannic & Boada-Bauxell
2016, or a derivation shows the paper wrong) applied here:

* the aerodynamic forces are rotated with alpha only (stability axes,
  ``aero_axes="stability"``, the benchmark's); the paper's wind axes
  R_{w->b}(alpha, beta) of eqs. (5), (11) are ``aero_axes="wind"``;
* one reference length (the mean chord) for every rate term;
* C_n = (C_nb0 + C_nba alpha) beta + ... (CALC eq. 27 misprints it);
* thrust T = k EPR + T0 along body x, below the c.g. by z_eng (eq. (12));
* ground effect through the main-gear height H_LG, not the c.g. altitude.

The aerodynamic centre sits at GA = (x_ac, 0, 0) from the c.g. (eq. (13));
x_ac = c-bar (-0.21 + 0.01 XCG) grows as the c.g. moves aft, so an aft c.g.
puts the lift ahead of it (nose-up moment -x_ac Z).

The nonlinear terms of eqs. (14)-(17) are supplied by an :class:`AeroTerms`
object: :class:`ExactTerms` here, the fuzzy rules of Tables 1-13 in
:mod:`tsdesign.fuzzy`; the rigid-body equations (8)-(13), (16) are shared.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Literal

import numpy as np

from ..errors import InvalidInput, OutOfValidityDomain, TrimError
from ..layout import Layout
from .a310_data import A310Aero, A310Parameters
from .base import NonlinearModel, Trim, finite_difference_jacobian
from .rotations import (
    euler_rates,
    euler_to_dcm,
    euler_to_quat,
    quat_rates,
    quat_to_dcm,
    quat_to_euler,
    stability_to_body,
    wind_to_body,
)

__all__ = [
    "A310Model",
    "AeroTerms",
    "ExactTerms",
    "gyroscopic_moments",
    "QUATERNION_STATES",
    "EULER_STATES",
    "A310_INPUTS",
]

QUATERNION_STATES = Layout(("u", "v", "w", "p", "q", "r", "q0", "q1", "q2", "q3", "x", "y", "z"),
                           ("m/s",) * 3 + ("rad/s",) * 3 + ("-",) * 4 + ("m",) * 3)
EULER_STATES = Layout(("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "x", "y", "z"),
                      ("m/s",) * 3 + ("rad/s",) * 3 + ("rad",) * 3 + ("m",) * 3)
A310_INPUTS = Layout(("epr", "da", "de", "dr"), ("-", "rad", "rad", "rad"))

Attitude = Literal["quaternion", "euler"]
AeroAxes = Literal["stability", "wind"]

# Trim: Newton iterations stop when the residual is below this (m/s^2, rad/s^2);
# the contract is 1e-9, double precision reaches ~1e-13 on these scales.
_TRIM_TOL = 1e-11
_TRIM_MAX_ITER = 50


def gyroscopic_moments(p, q, r, mx, my, mz, Ixx, Iyy, Izz, Ixz):
    """M − ω × (I ω) of [B24] eq. (8), I with its xz product: the moments the angular
    accelerations answer.  Plain arithmetic: arrays, floats, or compiled by numba (the
    landing loop's kernel, tsdesign.landing.compiled)."""
    hx = Ixx * p + Ixz * r
    hy = Iyy * q
    hz = Ixz * p + Izz * r
    return mx - (q * hz - r * hy), my - (r * hx - p * hz), mz - (p * hy - q * hx)


class AeroTerms(ABC):
    """The nonlinear terms of [B24] eqs. (14)-(17)."""

    @abstractmethod
    def air_data(self, vax, vay, vaz):
        """(V_a, alpha, beta) from the body air velocity, eq. (17)."""

    @abstractmethod
    def coefficients(self, alpha, beta, va, p, q, r, h_lg, da, de, dr):
        """(C_L, C_Y, C_D, C_l, C_m, C_n), eqs. (14)-(15)."""


class ExactTerms(AeroTerms):
    """Eqs. (14)-(17) evaluated directly (the nonlinear benchmark)."""

    def __init__(self, aero: A310Aero, mean_chord_m: float):
        self.aero = aero
        self.cbar = mean_chord_m

    def air_data(self, vax, vay, vaz):
        va = np.sqrt(vax * vax + vay * vay + vaz * vaz)
        if not np.all(va > 0.0):
            raise OutOfValidityDomain("Va", np.min(va), (0.0, math.inf), "airspeed must be positive")
        alpha = np.arctan2(vaz, vax)  # eq. (17): tan^-1(V_az / V_ax), quadrant-correct
        beta = np.arcsin(np.clip(vay / va, -1.0, 1.0))
        return va, alpha, beta

    def coefficients(self, alpha, beta, va, p, q, r, h_lg, da, de, dr):
        a = self.aero
        k = self.cbar / va
        CL = a.CL0 + a.CL_alpha * alpha + k * a.CL_q * q + a.CL_de * de + a.CL_H * np.exp(-a.lambda_L_per_m * h_lg)
        CY = a.CY_beta * beta + a.CY_dr * dr
        CD = a.CD0 + a.CD_alpha * alpha + a.CD_alpha2 * alpha * alpha
        Cl = a.Cl_beta * beta + k * (a.Cl_p * p + (a.Cl_r0 + a.Cl_r_alpha * alpha) * r) + a.Cl_da * da + a.Cl_dr * dr
        Cm = (
            a.Cm0
            + a.Cm_alpha * alpha
            + k * a.Cm_q * q
            + a.Cm_de * de
            + (a.Cm_H0 + a.Cm_H_alpha * alpha) * np.exp(-a.lambda_m_per_m * h_lg)
        )
        Cn = (
            (a.Cn_beta0 + a.Cn_beta_alpha * alpha) * beta
            + k * (a.Cn_r * r + (a.Cn_p0 + a.Cn_p_alpha * alpha) * p)
            + a.Cn_da * da
            + a.Cn_dr * dr
        )
        return CL, CY, CD, Cl, Cm, Cn


class A310Model(NonlinearModel):
    """The A310 6-DOF nonlinear model.

    Parameters
    ----------
    params : A310Parameters
    attitude : {"quaternion", "euler"}
        Quaternion Q (eq. (4), [B24]'s form) or roll-pitch-yaw angles (CALC's).
    aero_axes : {"stability", "wind"}
        Rotation of the aerodynamic force: R_{s->b}(alpha) (CALC, default) or
        R_{w->b}(alpha, beta) of eq. (5) ([B24] eq. (11) as printed).
    terms : AeroTerms, optional
        Source of the nonlinear terms (default :class:`ExactTerms`).

    Notes
    -----
    States (m/s, rad/s, rad, NED m with z down): see ``state_names``.  Inputs:
    EPR (dimensionless) and surface positions da, de, dr (rad).  Position z is
    measured from the runway plane (altitude above the runway is -z).
    """

    input_layout = A310_INPUTS

    def __init__(
        self,
        params: A310Parameters,
        *,
        attitude: Attitude = "quaternion",
        aero_axes: AeroAxes = "stability",
        terms: AeroTerms | None = None,
    ):
        if attitude not in ("quaternion", "euler"):
            raise InvalidInput(f"attitude must be 'quaternion' or 'euler', got {attitude!r}")
        if aero_axes not in ("stability", "wind"):
            raise InvalidInput(f"aero_axes must be 'stability' or 'wind', got {aero_axes!r}")
        self.params = params
        self.attitude = attitude
        self.aero_axes = aero_axes
        self.terms = terms if terms is not None else ExactTerms(params.aero, params.mean_chord_m)
        self.state_layout = QUATERNION_STATES if attitude == "quaternion" else EULER_STATES
        P = params
        det = P.Ixx_kg_m2 * P.Izz_kg_m2 - P.Ixz_kg_m2**2
        self._inv_xz = (P.Izz_kg_m2 / det, -P.Ixz_kg_m2 / det, P.Ixx_kg_m2 / det)

    def __repr__(self) -> str:
        return f"A310Model(attitude={self.attitude!r}, aero_axes={self.aero_axes!r}, terms={type(self.terms).__name__})"

    @property
    def actuators(self):
        return self.params.actuators

    # -- frames -----------------------------------------------------------
    def dcm(self, x: np.ndarray):
        """R_{b->v} elements r11..r33 of state(s) ``x``."""
        x = np.asarray(x, dtype=float)
        if self.attitude == "quaternion":
            return quat_to_dcm(x[..., 6], x[..., 7], x[..., 8], x[..., 9])
        return euler_to_dcm(x[..., 6], x[..., 7], x[..., 8])

    def gear_height_m(self, x: np.ndarray) -> np.ndarray:
        """H_LG: main-gear height above the runway, -z of X + R_{b->v} (dx_L, 0, dz_L), less
        the runway's rise ``params.runway_slope`` times the gear's x (flat runway: 0)."""
        x = np.asarray(x, dtype=float)
        R = self.dcm(x)
        P = self.params
        return (-(x[..., -1] + R[6] * P.gear_x_m + R[8] * P.gear_z_m)
                - P.runway_slope * (x[..., -3] + R[0] * P.gear_x_m + R[2] * P.gear_z_m))

    def ground_clearance_m(self, x: np.ndarray) -> np.ndarray:
        return self.gear_height_m(x)

    def check_state(self, x: np.ndarray) -> None:
        """A normalisable attitude quaternion and an airspeed in (1, 500] m/s
        (the fuzzy model's V_a bounds, docs/a310_benchmark.md §3)."""
        x = np.asarray(x, dtype=float)
        if self.attitude == "quaternion":
            qn = float(np.linalg.norm(x[6:10]))
            if not qn > 1e-6:
                raise OutOfValidityDomain("quaternion norm", qn, (1e-6, np.inf),
                                          "A310 attitude (q0..q3 must be normalisable; they are normalised)")
        va = float(np.linalg.norm(x[0:3]))
        if not 1.0 < va <= 500.0:
            raise OutOfValidityDomain("airspeed |(u, v, w)| (m/s, still air)", va, (1.0, 500.0), "A310 model")

    def project(self, x: np.ndarray) -> np.ndarray:
        """Normalise the quaternion (fixed-step integration policy)."""
        if self.attitude != "quaternion":
            return x
        x = np.array(x, dtype=float, copy=True)
        qn = np.sqrt(np.sum(x[..., 6:10] ** 2, axis=-1, keepdims=True))
        x[..., 6:10] /= qn
        return x

    def euler_angles(self, x: np.ndarray) -> np.ndarray:
        """(phi, theta, psi) of state(s) ``x``, shape (..., 3)."""
        x = np.asarray(x, dtype=float)
        if self.attitude == "euler":
            return x[..., 6:9]
        return np.stack(quat_to_euler(x[..., 6], x[..., 7], x[..., 8], x[..., 9]), axis=-1)

    def convert_state(self, x: np.ndarray, attitude: Attitude) -> np.ndarray:
        """The same physical state in the other attitude form."""
        x = np.asarray(x, dtype=float)
        if attitude == self.attitude:
            return x.copy()
        if attitude == "euler":
            att = self.euler_angles(x)
        else:
            att = np.stack(euler_to_quat(x[..., 6], x[..., 7], x[..., 8]), axis=-1)
        return np.concatenate([x[..., :6], att, x[..., -3:]], axis=-1)

    def air_data(self, x: np.ndarray, wind: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """V_a (m/s), alpha, beta (rad) and H_LG (m) of state(s) ``x``: eqs. (16)-(17) alone (the
        part of :meth:`derivatives` they are; one state by its floats path, as there)."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            d = self._evaluate(x, np.zeros(4), wind, detail=True)
            return {k: d[k] for k in ("Va", "alpha", "beta", "H_LG")}
        *_, va, alpha, beta, h_lg = self._air(x[..., 0], x[..., 1], x[..., 2], x[..., -3], x[..., -1], self.dcm(x),
                                              wind)
        return {"Va": va, "alpha": alpha, "beta": beta, "H_LG": h_lg}

    def _air(self, ub, vb, wb, x_pos, z_pos, R, wind):
        """(V_ax, V_ay, V_az, V_a, alpha, beta, H_LG) of the body velocity, position and R_{b->v} elements R."""
        P = self.params
        r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
        # eq. (16): air velocity in body axes, V_a = V - R_{v->b} W
        if wind is None:
            vax, vay, vaz = ub, vb, wb
        else:
            wind = np.asarray(wind, dtype=float)
            wn, we, wd = wind[..., 0], wind[..., 1], wind[..., 2]
            vax = ub - (r11 * wn + r21 * we + r31 * wd)
            vay = vb - (r12 * wn + r22 * we + r32 * wd)
            vaz = wb - (r13 * wn + r23 * we + r33 * wd)
        va, alpha, beta = self.terms.air_data(vax, vay, vaz)
        # the gear's height above the runway surface (gear_height_m): the ground effect's height
        h_lg = (-(z_pos + r31 * P.gear_x_m + r33 * P.gear_z_m)
                - P.runway_slope * (x_pos + r11 * P.gear_x_m + r13 * P.gear_z_m))
        return vax, vay, vaz, va, alpha, beta, h_lg

    def forces_and_moments(self, x: np.ndarray, u: np.ndarray, wind: np.ndarray | None = None) -> dict:
        """Body-axes forces (N) and moments (N m) by origin, and the
        intermediate quantities of eqs. (9)-(17)."""
        return self._evaluate(x, u, wind, detail=True)

    # -- dynamics -----------------------------------------------------------
    def derivatives(self, t: float, x: np.ndarray, u: np.ndarray, wind: np.ndarray | None = None) -> np.ndarray:
        """dx/dt of [B24] eq. (8) with forces (9)-(13), air data (16)-(17).

        ``x`` (..., n), ``u`` (..., 4), ``wind`` NED m/s (3,) or (..., 3).
        """
        return self._evaluate(x, u, wind, detail=False)

    def _evaluate(self, x, u, wind, detail: bool):
        P = self.params
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        single = x.ndim == 1 and u.ndim == 1
        if single:
            # one state (the simulation path): Python floats are several times
            # faster than numpy scalars for this scalar arithmetic
            xs = x.tolist()
            ub, vb, wb, p, q, r = xs[:6]
            x_pos, z_pos = xs[-3], xs[-1]
            if self.attitude == "quaternion":
                R = quat_to_dcm(*xs[6:10])
                att_args = xs[6:10]
            else:
                R = euler_to_dcm(*xs[6:9])
                att_args = xs[6:8]
            epr, da, de, dr = u.tolist()
        else:
            ub, vb, wb = x[..., 0], x[..., 1], x[..., 2]
            p, q, r = x[..., 3], x[..., 4], x[..., 5]
            x_pos, z_pos = x[..., -3], x[..., -1]
            R = self.dcm(x)
            att_args = [x[..., i] for i in range(6, 10 if self.attitude == "quaternion" else 8)]
            epr, da, de, dr = u[..., 0], u[..., 1], u[..., 2], u[..., 3]
        r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
        vax, vay, vaz, va, alpha, beta, h_lg = self._air(ub, vb, wb, x_pos, z_pos, R, wind)

        CL, CY, CD, Cl, Cm, Cn = self.terms.coefficients(alpha, beta, va, p, q, r, h_lg, da, de, dr)

        # eqs. (11), (18): F_a = q_d S R (C_X, C_Y, C_Z), C_X = -C_D, C_Z = -C_L
        qs = 0.5 * P.density_kg_m3 * va * va * P.wing_area_m2
        cx, cz = -CD, -CL
        if self.aero_axes == "stability":
            s11, s12, s13, s21, s22, s23, s31, s32, s33 = stability_to_body(alpha)
            fax = qs * (s11 * cx + s13 * cz)
            fay = qs * CY
            faz = qs * (s31 * cx + s33 * cz)
        else:
            s11, s12, s13, s21, s22, s23, s31, s32, s33 = wind_to_body(alpha, beta)
            fax = qs * (s11 * cx + s12 * CY + s13 * cz)
            fay = qs * (s21 * cx + s22 * CY + s23 * cz)
            faz = qs * (s31 * cx + s32 * CY + s33 * cz)

        # eq. (9): thrust along body x; eq. (10): gravity R_{v->b} (0, 0, m g)
        thrust = P.thrust_per_epr_N * epr + P.thrust_offset_N
        mg = P.mass_kg * P.gravity_m_s2
        fgx, fgy, fgz = mg * r31, mg * r32, mg * r33
        fx = fax + thrust + fgx
        fy = fay + fgy
        fz = faz + fgz

        # eqs. (12)-(13): M = q_d S c (C_l, C_m, C_n) + GA x F_a + GE x F_eng
        qsc = qs * P.mean_chord_m
        xa = P.aero_center_x_m
        mx = qsc * Cl
        my = qsc * Cm - xa * faz + P.engine_offset_z_m * thrust
        mz = qsc * Cn + xa * fay

        # eq. (8): translational and rotational dynamics
        m = P.mass_kg
        du = fx / m - (q * wb - r * vb)
        dv = fy / m - (r * ub - p * wb)
        dw = fz / m - (p * vb - q * ub)
        Iyy = P.Iyy_kg_m2
        ex, ey, ez = gyroscopic_moments(p, q, r, mx, my, mz, P.Ixx_kg_m2, Iyy, P.Izz_kg_m2, P.Ixz_kg_m2)
        i11, i13, i33 = self._inv_xz
        dp = i11 * ex + i13 * ez
        dq = ey / Iyy
        dr_ = i13 * ex + i33 * ez

        if self.attitude == "quaternion":
            datt = quat_rates(*att_args, p, q, r)
        else:
            datt = euler_rates(*att_args, p, q, r)
        dxn = r11 * ub + r12 * vb + r13 * wb
        dye = r21 * ub + r22 * vb + r23 * wb
        dzd = r31 * ub + r32 * vb + r33 * wb
        out = (du, dv, dw, dp, dq, dr_, *datt, dxn, dye, dzd)
        xdot = np.array(out, dtype=float) if single else np.stack(np.broadcast_arrays(*out), axis=-1)
        if not detail:
            return xdot
        return {
            "xdot": xdot,
            "Va": va,
            "alpha": alpha,
            "beta": beta,
            "H_LG": h_lg,
            "air_velocity_body": np.stack(np.broadcast_arrays(vax, vay, vaz), axis=-1),
            "coefficients": dict(CL=CL, CY=CY, CD=CD, Cl=Cl, Cm=Cm, Cn=Cn),
            "dynamic_pressure_Pa": 0.5 * P.density_kg_m3 * va * va,
            "thrust_N": thrust,
            "F_aero": np.stack(np.broadcast_arrays(fax, fay, faz), axis=-1),
            "F_gravity": np.stack(np.broadcast_arrays(fgx, fgy, fgz), axis=-1),
            "F_engine": np.stack(np.broadcast_arrays(thrust, 0.0 * thrust, 0.0 * thrust), axis=-1),
            "M_total": np.stack(np.broadcast_arrays(mx, my, mz), axis=-1),
            "M_engine": np.stack(
                np.broadcast_arrays(0.0 * thrust, P.engine_offset_z_m * thrust, 0.0 * thrust), axis=-1
            ),
        }

    # -- trim -----------------------------------------------------------------
    def calibrated_to_true(self, calibrated_airspeed_m_s: float) -> float:
        """V_a = V_c / sqrt(rho / rho_cal) (CALC)."""
        return calibrated_airspeed_m_s / math.sqrt(self.params.density_kg_m3 / self.params.calibration_density_kg_m3)

    def trim(
        self,
        *,
        calibrated_airspeed_m_s: float | None = None,
        airspeed_m_s: float | None = None,
        flight_path_angle_rad: float = 0.0,
        gear_height_m: float | None = None,
        altitude_m: float | None = None,
        wind_ned_m_s=(0.0, 0.0, 0.0),
    ) -> Trim:
        """Steady wings-level flight as the benchmark defines it.

        Unknowns EPR, theta, delta_e, u, w, z (p = q = r = v = phi = psi = 0,
        delta_a = delta_r = 0) such that u', w', q' = 0 at the given airspeed,
        air-path angle gamma = theta - alpha and height.

        Parameters
        ----------
        calibrated_airspeed_m_s, airspeed_m_s : float, optional
            At most one.  Default: the CALC approach speed
            V_c = 2.572 + 0.5144 max(119 sqrt(m_t / 140), 118) m/s.
        flight_path_angle_rad : float
            Air-path angle gamma (negative descending), |gamma| < 30 deg.
        gear_height_m, altitude_m : float, optional
            At most one: main-gear height H_LG or c.g. altitude -z above the
            runway.  Default H_LG = 500 m (the paper's validation trim).
        wind_ned_m_s : (3,) array
            Constant wind; the air-relative state is trimmed and the body
            ground velocity is V = V_a + R_{v->b} W.

        Returns
        -------
        Trim
            ``residual`` is max |u', v', w', p', q', r', attitude rates|.
        """
        P = self.params
        if calibrated_airspeed_m_s is not None and airspeed_m_s is not None:
            raise InvalidInput("give calibrated_airspeed_m_s or airspeed_m_s, not both")
        if gear_height_m is not None and altitude_m is not None:
            raise InvalidInput("give gear_height_m or altitude_m, not both")
        if airspeed_m_s is None:
            vc = P.approach_calibrated_airspeed_m_s if calibrated_airspeed_m_s is None else calibrated_airspeed_m_s
            if not (vc > 0):
                raise InvalidInput(f"calibrated_airspeed_m_s must be > 0, got {vc}")
            va = self.calibrated_to_true(vc)
        else:
            va = float(airspeed_m_s)
        if not (0.0 < va <= 500.0):
            raise InvalidInput(f"airspeed must be in (0, 500] m/s, got {va}")
        gamma = float(flight_path_angle_rad)
        if abs(gamma) >= math.radians(30.0):
            raise InvalidInput(f"flight_path_angle_rad must be within +-30 deg (+-0.5236 rad), got {gamma}")
        height_kind, height = ("gear", 500.0) if gear_height_m is None and altitude_m is None else (
            ("gear", float(gear_height_m)) if gear_height_m is not None else ("cg", float(altitude_m))
        )
        if height < 0.0:
            which = "gear_height_m" if height_kind == "gear" else "altitude_m"
            raise InvalidInput(f"{which} must be >= 0, got {height}")
        wind = np.asarray(wind_ned_m_s, dtype=float)
        if wind.shape != (3,) or not np.all(np.isfinite(wind)):
            raise InvalidInput(f"wind_ned_m_s must be three finite numbers (N, E, D m/s), got {wind_ned_m_s!r}")

        def state_input(z):
            """z = (alpha, epr, de) -> (x, u), batched over leading axes."""
            z = np.asarray(z, dtype=float)
            alpha, epr, de = z[..., 0], z[..., 1], z[..., 2]
            theta = alpha + gamma
            zero = 0.0 * alpha
            ct, st = np.cos(theta), np.sin(theta)
            # body ground velocity = air velocity + R_{v->b} W (phi = psi = 0)
            wbx = ct * wind[0] - st * wind[2]
            wby = zero + wind[1]
            wbz = st * wind[0] + ct * wind[2]
            ub = va * np.cos(alpha) + wbx
            wb = va * np.sin(alpha) + wbz
            if height_kind == "gear":
                zpos = -height - ((-st) * P.gear_x_m + ct * P.gear_z_m)
            else:
                zpos = zero - height
            if self.attitude == "quaternion":
                att = (np.cos(0.5 * theta), zero, np.sin(0.5 * theta), zero)
            else:
                att = (zero, theta, zero)
            x = np.stack([ub, wby, wb, zero, zero, zero, *att, zero, zero, zpos], axis=-1)
            uu = np.stack([epr, zero, de, zero], axis=-1)
            return x, uu

        def residual_vec(z):
            x, uu = state_input(z)
            f = self.derivatives(0.0, x, uu, wind)
            return np.stack([f[..., 0], f[..., 2], f[..., 4]], axis=-1)

        # initial guess: lift = weight, thrust = drag, moment balance
        z = np.array([math.radians(3.0), 1.2, 0.0])
        res = residual_vec(z)
        for _ in range(_TRIM_MAX_ITER):
            if np.max(np.abs(res)) < _TRIM_TOL:
                break
            J = finite_difference_jacobian(residual_vec, z)
            step = np.linalg.solve(J, -res)
            # damped Newton: halve the step until the residual decreases
            lam = 1.0
            while lam > 1e-4:
                z_new = z + lam * step
                res_new = residual_vec(z_new)
                decreased = np.max(np.abs(res_new)) < np.max(np.abs(res)) * (1 - 1e-4 * lam)
                if np.all(np.isfinite(res_new)) and decreased:
                    break
                lam *= 0.5
            z, res = z_new, res_new
        x, uu = state_input(z)
        f = self.derivatives(0.0, x, uu, wind)
        zero_rows = list(range(6)) + list(range(6, self.n_states - 3))
        residual = float(np.max(np.abs(f[zero_rows])))
        if not residual < 1e-9:
            raise TrimError(
                f"A310 trim did not converge: residual {residual:.3g} > 1e-9 at V_a = {va:.3f} m/s, "
                f"gamma = {gamma:.4f} rad (alpha = {z[0]:.4f} rad, EPR = {z[1]:.4f}, de = {z[2]:.4f} rad)"
            )
        if not (abs(z[0]) < math.radians(30.0)):
            raise TrimError(f"A310 trim found an implausible angle of attack {math.degrees(z[0]):.2f} deg")
        d = self._evaluate(x, uu, wind, detail=True)
        info = {
            "alpha_rad": float(z[0]),
            "theta_rad": float(z[0] + gamma),
            "flight_path_angle_rad": gamma,
            "airspeed_m_s": va,
            "calibrated_airspeed_m_s": va * math.sqrt(P.density_kg_m3 / P.calibration_density_kg_m3),
            "gear_height_m": float(d["H_LG"]),
            "altitude_m": float(-x[-1]),
            "thrust_N": float(d["thrust_N"]),
            "density_kg_m3": P.density_kg_m3,
        }
        return Trim(x=x, u=uu, residual=residual, state_names=self.state_names, input_names=self.input_names, info=info)
