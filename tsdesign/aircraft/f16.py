"""F-16 longitudinal model in wind axes (Stevens & Lewis; [C] eq. 15).

(Over 400 lines on purpose: the equations, the trim and the Jacobian policy
of one aircraft, each beside the equation it implements.)

.. math::

    m \\dot V &= T\\cos\\alpha - D - m g \\sin(\\theta - \\alpha) \\\\
    m V \\dot\\alpha &= -T\\sin\\alpha - L + m g\\cos(\\theta - \\alpha) + m V q \\\\
    I_{yy}\\dot q &= \\bar q S \\bar c\\, C_{m,tot} ,\\quad \\dot\\theta = q ,\\quad
    \\dot h = V\\sin(\\theta - \\alpha)

with :math:`L = \\bar q S (-C_Z\\cos\\alpha + C_X\\sin\\alpha)`,
:math:`D = \\bar q S (-C_X\\cos\\alpha - C_Z\\sin\\alpha)`, and the
Stevens & Lewis build-up (their subroutine F, longitudinal part)

.. math::

    C_X &= C_X(\\alpha, \\delta_e) + c_q C_{Xq}(\\alpha) ,\\qquad
    C_Z = C_Z(\\alpha) - 0.19\\,\\delta_e/25 + c_q C_{Zq}(\\alpha) \\\\
    C_m &= C_m(\\alpha, \\delta_e) + c_q C_{mq}(\\alpha) + C_Z (x_{cg,ref} - x_{cg}) ,\\qquad
    c_q = \\bar c q / (2V)

α and δe enter the tables in degrees (×57.29578, the book's constant).
Thrust acts along body x through the c.g. ([C] eq. 15 with α_T = 0, no thrust
moment).  ``equations="body"`` integrates the same forces in body axes
(u = V cos α, w = V sin α) and converts back: the two forms agree to round-off.

The 5-state form is exact for the longitudinal plane except for the engine
gyroscopic coupling of the 6-DOF model (ṗ, ṙ ∝ h_E q), which it drops.

State ``(V, alpha, q, theta, h)`` [m/s, rad, rad/s, rad, m], plus ``power``
[%] with ``engine="lag"``; input ``(throttle, elevator)`` [0-1, rad,
positive trailing edge down].
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidInput, OutOfValidityDomain, TrimError
from ..layout import Layout
from .actuators import ActuatorSet
from .base import NonlinearModel, Trim, finite_difference_jacobian
from .f16_data import F16Parameters
from .trim import TrimFamily

__all__ = ["F16Model", "F16_STATES", "F16_LAG_STATES", "F16_INPUTS", "TrimFamily"]  # TrimFamily: from .trim

F16_STATES = Layout(("V", "alpha", "q", "theta", "h"), ("m/s", "rad", "rad/s", "rad", "m"))
F16_LAG_STATES = Layout(("V", "alpha", "q", "theta", "h", "power"), ("m/s", "rad", "rad/s", "rad", "m", "%"))
F16_INPUTS = Layout(("throttle", "elevator"), ("-", "rad"))

_TRIM_TOL = 1e-12  # Newton stops here; the contract is residual <= 1e-10
_TRIM_MAX_IT = 60


class F16Model(NonlinearModel):
    """The F-16 longitudinal plant.

    Parameters
    ----------
    params : F16Parameters
        From ``load_aircraft("f16")``.
    engine : {"static", "lag"}
        ``"static"`` (default): engine power at its steady state
        tgear(throttle).  ``"lag"``: the state ``power`` (%) with the S&L
        power lag (subroutine PDOT).
    equations : {"wind", "body"}
        The wind-axes form of [C] eq. (15) (default) or the body-axes form.
    """

    speed_state = "V"      # the trim family's axes (TP sampling, scheduled offsets)
    altitude_state = "h"

    input_layout = F16_INPUTS

    def __init__(self, params: F16Parameters, *, engine: str = "static", equations: str = "wind"):
        if engine not in ("static", "lag"):
            raise InvalidInput(f"engine must be 'static' or 'lag', got {engine!r}")
        if equations not in ("wind", "body"):
            raise InvalidInput(f"equations must be 'wind' or 'body', got {equations!r}")
        self.params = params
        self.engine = engine
        self.equations = equations
        self.state_layout = F16_LAG_STATES if engine == "lag" else F16_STATES
        p = params
        self._m = p.mass_kg
        self._qS_over_m = p.wing_area_m2 / p.mass_kg
        self._qSc_over_I = p.wing_area_m2 * p.mean_chord_m / p.Iyy_kg_m2
        self._half_c = 0.5 * p.mean_chord_m
        self._dpr = p.degrees_per_radian
        self._dxcg = p.xcg_ref_mac - p.xcg_mac
        self._env = p.envelope

    def __repr__(self) -> str:
        return f"F16Model(engine={self.engine!r}, equations={self.equations!r}, xcg={self.params.xcg_mac})"

    @property
    def actuators(self) -> ActuatorSet:
        """Throttle clipped to 0..1 (no lag); elevator servo 20.2 rad/s, ±25°, 60°/s ([SL])."""
        return self.params.actuators

    # -- atmosphere and engine --------------------------------------------
    def atmosphere(self, h_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Density [kg/m³] and speed of sound [m/s], [SL] subroutine ADC."""
        p = self.params
        tfac = 1.0 - p.lapse_per_m * np.asarray(h_m, dtype=float)
        T = np.where(h_m >= p.tropopause_m, p.T_trop_K, p.T0_K * tfac)
        rho = p.rho0_kg_m3 * tfac**p.density_exponent
        return rho, np.sqrt(p.heat_capacity_ratio * p.gas_constant_J_kg_K * T)

    def tgear(self, throttle: np.ndarray) -> np.ndarray:
        """Commanded power [%] for a throttle setting, [SL] TGEAR."""
        p = self.params
        th = np.asarray(throttle, dtype=float)
        return np.where(th <= p.military_throttle, p.gearing_low * th, p.gearing_high * th + p.gearing_high_offset)

    def power_rate(self, power: np.ndarray, command: np.ndarray) -> np.ndarray:
        """Power lag Ṗ [%/s], [SL] PDOT/RTAU."""
        p = self.params
        P = np.asarray(power, dtype=float)
        Pc = np.asarray(command, dtype=float)
        mil = p.military_power
        hot = P >= mil
        target = np.where(Pc >= mil, np.where(hot, Pc, p.ab_light_target), np.where(hot, p.ab_drop_target, Pc))
        dp = target - P
        slope = (p.rtau_slow - p.rtau_fast) / (p.rtau_knee_high - p.rtau_knee_low)
        rtau = np.clip(p.rtau_fast + slope * (dp - p.rtau_knee_low), p.rtau_slow, p.rtau_fast)
        rate = np.where(hot, p.ab_rate, rtau)
        return rate * dp

    def thrust_N(self, power: np.ndarray, h_m: np.ndarray, mach: np.ndarray) -> np.ndarray:
        """Thrust [N] from power [%], altitude and Mach, [SL] THRUST."""
        t = self.params.tables
        P = np.asarray(power, dtype=float)
        idle = t.thrust_idle(h_m, mach)
        mil = t.thrust_military(h_m, mach)
        pm = self.params.military_power
        low = idle + (mil - idle) * (P / pm)
        high = mil + (t.thrust_maximum(h_m, mach) - mil) * ((P - pm) / pm)
        return np.where(P < pm, low, high)

    def aero_coefficients(
        self, alpha_rad: np.ndarray, q_rad_s: np.ndarray, V_m_s: np.ndarray, elevator_rad: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Body-axis (CX, CZ, Cm) totals of the S&L build-up (module docstring)."""
        t = self.params.tables
        a = alpha_rad * self._dpr
        de = elevator_rad * self._dpr
        cq = self._half_c * q_rad_s / V_m_s
        cx = t.CX(a, de) + cq * t.CXq(a)
        cz = t.CZ(a) + self.params.CZ_elevator_per_deg * de + cq * t.CZq(a)
        cm = t.Cm(a, de) + cq * t.Cmq(a) + cz * self._dxcg
        return cx, cz, cm

    # -- the equations -------------------------------------------------------
    def _thrust_mach_max(self) -> float:
        """The largest Mach number of the engine tables."""
        t = self.params.tables
        return float(min(np.max(tab.y_axis.breakpoints) for tab in (t.thrust_idle, t.thrust_military,
                                                                      t.thrust_maximum)))

    def check_state(self, x: np.ndarray) -> None:
        """Inside the table envelope (:meth:`check_envelope`)."""
        self.check_envelope(np.asarray(x, dtype=float))

    def check_envelope(self, x: np.ndarray) -> None:
        """Raise :class:`OutOfValidityDomain` if a state (any batch row) is
        outside the envelope of ``models/f16.toml`` or not finite."""
        for name, col in (("V", 0), ("alpha", 1), ("h", 4)):
            lo, hi = self._env[name]
            v = x[..., col]
            bad = ~((v >= lo) & (v <= hi))
            if np.any(bad):
                worst = v[bad].flat[0]
                raise OutOfValidityDomain(name, worst, (lo, hi), "F-16 table envelope, models/f16.toml [envelope]")
        if not np.all(np.isfinite(x)):
            raise OutOfValidityDomain("state", float("nan"), (-np.inf, np.inf), "non-finite F-16 state")

    def derivatives(self, t: float, x: np.ndarray, u: np.ndarray, wind: np.ndarray | None = None) -> np.ndarray:
        """ẋ for states (..., 5|6) and inputs (..., 2), broadcast over batches.

        Raises
        ------
        OutOfValidityDomain
            A state outside ``[envelope]`` (V, α, h) or non-finite.
        """
        if wind is not None:
            raise InvalidInput("the F-16 longitudinal model takes no wind (wind must be None)")
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.ndim == 1 and u.ndim == 1:
            return np.array(self._derivatives_scalar(x.tolist(), u.tolist()))
        self.check_envelope(x)
        if not np.all(np.isfinite(u)):
            raise InvalidInput("F-16 inputs (throttle, elevator) must be finite")
        V, alpha, q, theta, h = x[..., 0], x[..., 1], x[..., 2], x[..., 3], x[..., 4]
        throttle, elevator = u[..., 0], u[..., 1]
        p = self.params
        rho, a_snd = self.atmosphere(h)
        qbar = 0.5 * rho * V * V
        command = self.tgear(throttle)
        power = x[..., 5] if self.engine == "lag" else command
        T = self.thrust_N(power, h, V / a_snd)
        cx, cz, cm = self.aero_coefficients(alpha, q, V, elevator)
        g = p.gravity_m_s2
        ca, sa = np.cos(alpha), np.sin(alpha)
        fx = qbar * self._qS_over_m * cx + T / self._m  # body-axis specific forces
        fz = qbar * self._qS_over_m * cz
        if self.equations == "wind":
            gam = theta - alpha
            Vdot = fx * ca + fz * sa - g * np.sin(gam)
            alphadot = q + (-fx * sa + fz * ca + g * np.cos(gam)) / V
        else:
            ub, wb = V * ca, V * sa
            udot = -q * wb - g * np.sin(theta) + fx
            wdot = q * ub + g * np.cos(theta) + fz
            Vdot = (ub * udot + wb * wdot) / V
            alphadot = (ub * wdot - wb * udot) / (ub * ub + wb * wb)
        qdot = qbar * self._qSc_over_I * cm
        hdot = V * np.sin(theta - alpha)
        cols = [Vdot, alphadot, qdot, q, hdot]
        if self.engine == "lag":
            cols.append(self.power_rate(power, command))
        return np.stack(np.broadcast_arrays(*cols), axis=-1)

    def _derivatives_scalar(self, x: list[float], u: list[float]) -> list[float]:
        """:meth:`derivatives` for one point on Python floats (simulation path;
        the same equations, checked against the batch path by the tests)."""
        p = self.params
        t = p.tables
        V, alpha, q, theta, h = x[0], x[1], x[2], x[3], x[4]
        for name, v in (("V", V), ("alpha", alpha), ("h", h)):
            lo, hi = self._env[name]
            if not lo <= v <= hi:
                raise OutOfValidityDomain(name, v, (lo, hi), "F-16 table envelope, models/f16.toml [envelope]")
        if not (math.isfinite(q) and math.isfinite(theta) and all(math.isfinite(c) for c in u)):
            raise InvalidInput(f"F-16 state and inputs must be finite, got x = {x}, u = {u}")
        throttle, elevator = u[0], u[1]
        tfac = 1.0 - p.lapse_per_m * h
        T_air = p.T_trop_K if h >= p.tropopause_m else p.T0_K * tfac
        rho = p.rho0_kg_m3 * tfac**p.density_exponent
        mach = V / math.sqrt(p.heat_capacity_ratio * p.gas_constant_J_kg_K * T_air)
        qbar = 0.5 * rho * V * V
        if throttle <= p.military_throttle:
            command = p.gearing_low * throttle
        else:
            command = p.gearing_high * throttle + p.gearing_high_offset
        power = x[5] if self.engine == "lag" else command
        pm = p.military_power
        mil = t.thrust_military.scalar(h, mach)
        if power < pm:
            idle = t.thrust_idle.scalar(h, mach)
            T = idle + (mil - idle) * (power / pm)
        else:
            T = mil + (t.thrust_maximum.scalar(h, mach) - mil) * ((power - pm) / pm)
        a = alpha * self._dpr
        de = elevator * self._dpr
        cq = self._half_c * q / V
        cx = t.CX.scalar(a, de) + cq * t.CXq.scalar(a)
        cz = t.CZ.scalar(a) + p.CZ_elevator_per_deg * de + cq * t.CZq.scalar(a)
        cm = t.Cm.scalar(a, de) + cq * t.Cmq.scalar(a) + cz * self._dxcg
        g = p.gravity_m_s2
        ca, sa = math.cos(alpha), math.sin(alpha)
        fx = qbar * self._qS_over_m * cx + T / self._m
        fz = qbar * self._qS_over_m * cz
        if self.equations == "wind":
            gam = theta - alpha
            Vdot = fx * ca + fz * sa - g * math.sin(gam)
            alphadot = q + (-fx * sa + fz * ca + g * math.cos(gam)) / V
        else:
            ub, wb = V * ca, V * sa
            udot = -q * wb - g * math.sin(theta) + fx
            wdot = q * ub + g * math.cos(theta) + fz
            Vdot = (ub * udot + wb * wdot) / V
            alphadot = (ub * wdot - wb * udot) / (ub * ub + wb * wb)
        out = [Vdot, alphadot, qbar * self._qSc_over_I * cm, q, V * math.sin(theta - alpha)]
        if self.engine == "lag":
            out.append(float(self.power_rate(power, command)))
        return out

    def forces(self, x: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        """Thrust, lift, drag [N], pitching moment [N m], q̄ [Pa], Mach and power [%]."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        V, alpha, q, h = x[..., 0], x[..., 1], x[..., 2], x[..., 4]
        rho, a_snd = self.atmosphere(h)
        qbar = 0.5 * rho * V * V
        power = x[..., 5] if self.engine == "lag" else self.tgear(u[..., 0])
        mach = V / a_snd
        cx, cz, cm = self.aero_coefficients(alpha, q, V, u[..., 1])
        S = self.params.wing_area_m2
        ca, sa = np.cos(alpha), np.sin(alpha)
        return {
            "thrust_N": self.thrust_N(power, h, mach),
            "lift_N": qbar * S * (-cz * ca + cx * sa),
            "drag_N": qbar * S * (-cx * ca - cz * sa),
            "pitch_moment_N_m": qbar * S * self.params.mean_chord_m * cm,
            "dynamic_pressure_Pa": qbar,
            "mach": mach,
            "power_percent": power,
        }

    # -- trim ----------------------------------------------------------------
    def _trim_states(self, V, h, gamma, z):
        """States and inputs for trim unknowns z = (alpha, throttle, elevator)."""
        alpha, th, de = z[..., 0], z[..., 1], z[..., 2]
        cols = [V, alpha, np.zeros_like(alpha), alpha + gamma, h]
        if self.engine == "lag":
            cols.append(self.tgear(th))
        return np.stack(cols, axis=-1), np.stack([th, de], axis=-1)

    def _trim_residual(self, V, h, gamma, z):
        x, u = self._trim_states(V, h, gamma, z)
        return self.derivatives(0.0, x, u)[..., :3]

    def _alpha_guess(self, V, h, gamma):
        """α where the lift coefficient (elevator 0) matches weight·cos γ."""
        rho, _ = self.atmosphere(h)
        cl_req = self._m * self.params.gravity_m_s2 * np.cos(gamma) / (0.5 * rho * V**2 * self.params.wing_area_m2)
        lo, hi = self._env["alpha"]
        grid = np.linspace(max(lo, np.radians(-10.0)), min(hi, np.radians(45.0)), 221)
        cx, cz, _ = self.aero_coefficients(grid, 0.0, 1.0, 0.0)
        cl = -cz * np.cos(grid) + cx * np.sin(grid)
        k = np.argmin(np.abs(cl[None, :] - cl_req[:, None]), axis=1)
        return grid[k]

    def _solve_trim(self, V, h, gamma):
        """Damped Newton on (alpha, throttle, elevator), batched over points."""
        N = V.size
        z = np.stack([self._alpha_guess(V, h, gamma), np.full(N, 0.3), np.zeros(N)], axis=-1)
        a_lo, a_hi = self._env["alpha"]
        margin = 1e-4  # keeps the finite-difference steps inside the envelope

        def R(zz):
            zz = zz.copy()
            zz[:, 0] = np.clip(zz[:, 0], a_lo + margin, a_hi - margin)
            return self._trim_residual(V, h, gamma, zz), zz

        r, z = R(z)
        for _ in range(_TRIM_MAX_IT):
            norm = np.max(np.abs(r), axis=1)
            active = norm > _TRIM_TOL
            if not np.any(active):
                break
            idx = np.nonzero(active)[0]
            Va, ha, ga = V[idx], h[idx], gamma[idx]

            def res(pts, Va=Va, ha=ha, ga=ga):
                k = pts.shape[0] // Va.size
                return self._trim_residual(np.tile(Va, k), np.tile(ha, k), np.tile(ga, k), pts)

            J = finite_difference_jacobian(res, z[idx])
            try:
                dz = -np.linalg.solve(J, r[idx][..., None])[..., 0]
            except np.linalg.LinAlgError:
                dz = -np.einsum("nij,nj->ni", np.linalg.pinv(J), r[idx])
            # limit the step: 5 deg of alpha, 0.5 throttle, 10 deg of elevator
            scale = np.max(np.abs(dz) / np.array([0.087, 0.5, 0.175]), axis=1)
            dz /= np.maximum(1.0, scale)[:, None]
            lam = np.ones(idx.size)
            z_new = z[idx] + dz
            for _ in range(30):
                r_new = self._trim_residual(Va, ha, ga, _clip_alpha(z_new, a_lo + margin, a_hi - margin))
                better = np.max(np.abs(r_new), axis=1) < (1.0 - 1e-4 * lam) * norm[idx]
                if np.all(better):
                    break
                lam = np.where(better, lam, 0.5 * lam)
                z_new = np.where(better[:, None], z_new, z[idx] + lam[:, None] * dz)
            z[idx] = _clip_alpha(z_new, a_lo + margin, a_hi - margin)
            r, z = R(z)
        return z, np.max(np.abs(r), axis=1)

    def trim(self, *, airspeed_m_s: float, altitude_m: float, flight_path_angle_rad: float = 0.0) -> Trim:
        """Steady wings-level flight: q = 0, θ = α + γ, V̇ = α̇ = q̇ = 0.

        Solves for (α, throttle, elevator) by damped Newton; ``residual`` is
        max(|V̇|, |α̇|, |q̇|) (≤ 1e-10 or :class:`TrimError`).  With
        ``engine="lag"`` the power state is at its steady state tgear(throttle).
        """
        fam = self._trim_points(np.array([airspeed_m_s], float), np.array([altitude_m], float),
                                flight_path_angle_rad)
        x, u, res = fam
        x, u, res = x[0], u[0], float(res[0])
        if res > 1e-10:
            raise TrimError(
                f"F-16 trim did not converge at V = {airspeed_m_s} m/s, h = {altitude_m} m, "
                f"gamma = {flight_path_angle_rad} rad: residual {res:.3g} (alpha {np.degrees(x[1]):.2f} deg, "
                f"throttle {u[0]:.3f}, elevator {np.degrees(u[1]):.2f} deg); the condition may be outside "
                "the flight envelope"
            )
        f = {k: float(v) for k, v in self.forces(x, u).items()}
        where = f"V = {airspeed_m_s} m/s, h = {altitude_m} m, gamma = {np.degrees(flight_path_angle_rad):.3g} deg"
        lo, hi = self.actuators.limits(u)
        for name, val, a, b in zip(self.input_names, u, lo, hi, strict=True):
            if not a - 1e-12 <= val <= b + 1e-12:
                shown = f"{np.degrees(val):.4g} deg" if name == "elevator" else f"{val:.4g}"
                raise TrimError(f"F-16 trim at {where} needs {name} {shown}, beyond its position limits "
                                f"({a:.4g}..{b:.4g} in SI): not a condition the aircraft can hold")
        mach_hi = self._thrust_mach_max()
        if f["mach"] > mach_hi + 1e-9:
            raise TrimError(f"F-16 trim at {where} is at Mach {f['mach']:.3f}, beyond the thrust tables "
                            f"(Mach 0..{mach_hi:g}, models/f16_tables.toml)")
        info = {
            "alpha_rad": float(x[1]),
            "flight_path_angle_rad": float(flight_path_angle_rad),
            "elevator_deg": float(np.degrees(u[1])),
            **f,
        }
        return Trim(x=x, u=u, residual=res, state_names=self.state_names, input_names=self.input_names, info=info)

    def _trim_points(self, V, h, gamma):
        V = np.asarray(V, dtype=float).ravel()
        h = np.asarray(h, dtype=float).ravel()
        g = np.broadcast_to(np.asarray(gamma, dtype=float), V.shape).copy()
        for name, vals in (("V", V), ("h", h)):
            lo, hi = self._env[name]
            bad = ~((vals >= lo) & (vals <= hi))
            if np.any(bad):
                label = {"V": "airspeed_m_s", "h": "altitude_m"}[name]
                raise OutOfValidityDomain(label, vals[bad][0], (lo, hi), "F-16 trim, models/f16.toml [envelope]")
        z, res = self._solve_trim(V, h, g)
        x, u = self._trim_states(V, h, g, z)
        return x, u, res

    def trim_family(
        self, airspeeds_m_s: np.ndarray, altitudes_m: np.ndarray, *, flight_path_angle_rad: float = 0.0
    ) -> TrimFamily:
        """Trims on the grid airspeeds × altitudes (one batched Newton solve).

        Raises
        ------
        TrimError
            Naming the grid points that did not converge to 1e-10.
        """
        return TrimFamily.from_grid(
            "F-16", airspeeds_m_s, altitudes_m, lambda V, h: self._trim_points(V, h, flight_path_angle_rad),
            tol=1e-10, flight_path_angle_rad=flight_path_angle_rad, state_names=self.state_names,
            input_names=self.input_names)


def _clip_alpha(z: np.ndarray, lo: float, hi: float) -> np.ndarray:
    out = z.copy()
    out[:, 0] = np.clip(out[:, 0], lo, hi)
    return out
