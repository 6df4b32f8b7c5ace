"""Parameters of the A310 plant, read from ``models/a310.toml``.

The loader converts to SI once: degrees to radians, chord fractions and
percent of chord to metres, Celsius to kelvin; it rejects missing fields,
wrong types, non-physical values and unknown keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ModelDefinitionError
from .actuators import ActuatorSet, ActuatorSpec
from .reader import TableReader
from .sensors import read_sensors

__all__ = ["A310Parameters", "A310Aero", "parse_a310"]

_AERO_KEYS = (
    "CL0 CL_alpha CL_q CL_de CL_H lambda_L_per_m CD0 CD_alpha CD_alpha2 CY_beta CY_dr "
    "Cl_beta Cl_p Cl_r0 Cl_r_alpha Cl_da Cl_dr Cm0 Cm_alpha Cm_q Cm_de Cm_H0 Cm_H_alpha "
    "lambda_m_per_m Cn_beta0 Cn_beta_alpha Cn_p0 Cn_p_alpha Cn_r Cn_da Cn_dr"
).split()


@dataclass(frozen=True)
class A310Aero:
    """Aerodynamic coefficients of [B24] eqs. (14)-(15) (per rad; lambdas per m)."""

    CL0: float
    CL_alpha: float
    CL_q: float
    CL_de: float
    CL_H: float
    lambda_L_per_m: float
    CD0: float
    CD_alpha: float
    CD_alpha2: float
    CY_beta: float
    CY_dr: float
    Cl_beta: float
    Cl_p: float
    Cl_r0: float
    Cl_r_alpha: float
    Cl_da: float
    Cl_dr: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_de: float
    Cm_H0: float
    Cm_H_alpha: float
    lambda_m_per_m: float
    Cn_beta0: float
    Cn_beta_alpha: float
    Cn_p0: float
    Cn_p_alpha: float
    Cn_r: float
    Cn_da: float
    Cn_dr: float


@dataclass(frozen=True)
class A310Parameters:
    """Everything the A310 equations need, in SI."""

    mass_kg: float
    Ixx_kg_m2: float
    Iyy_kg_m2: float
    Izz_kg_m2: float
    Ixz_kg_m2: float
    xcg_fraction_mac: float
    wing_area_m2: float
    mean_chord_m: float
    engine_offset_z_m: float
    aero_center_x_m: float
    gear_x_m: float
    gear_z_m: float
    thrust_per_epr_N: float
    thrust_offset_N: float
    density_kg_m3: float
    gravity_m_s2: float
    calibration_density_kg_m3: float
    approach_calibrated_airspeed_m_s: float
    aero: A310Aero
    actuators: ActuatorSet
    fuzzy_bounds: dict[str, tuple[float, float]]
    sensors: dict[str, tuple[float, str]] = field(default_factory=dict)  # [sensors]: state -> (sigma SI, basis)
    # the runway's slope dh/dx along the landing direction (positive: uphill; CALC Table 5's dispersion):
    # the gear height and the ground effect count from the runway surface at the gear's x (the terrain
    # before the threshold is taken as the runway plane extended); 0: a flat runway
    runway_slope: float = 0.0

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia tensor [[Ixx, 0, Ixz], [0, Iyy, 0], [Ixz, 0, Izz]] (kg m^2).

        The file's Ixz is taken as the (1, 3) element of the tensor.
        """
        return np.array(
            [
                [self.Ixx_kg_m2, 0.0, self.Ixz_kg_m2],
                [0.0, self.Iyy_kg_m2, 0.0],
                [self.Ixz_kg_m2, 0.0, self.Izz_kg_m2],
            ]
        )


def _density(atm: TableReader) -> float:
    """rho = (353 / T)(T / T0)^5.25, T = T0 - 6.5e-3 H_runway (CALC), unless
    ``atmosphere.density_kg_m3`` is given."""
    rho = atm.optional_number("density_kg_m3", low=0.0, high=2.0, low_open=True)
    t_c = atm.number("runway_temperature_degC", low=-80.0, high=60.0)
    elev = atm.number("runway_elevation_m", low=-500.0, high=6000.0)
    offset = atm.number("celsius_offset_K", low=273.0, high=273.15)
    if rho is not None:
        return rho
    t0 = t_c + offset
    t = t0 - 6.5e-3 * elev
    return (353.0 / t) * (t / t0) ** 5.25


def parse_a310(root: TableReader, path: Path | None = None) -> A310Parameters:
    """Build :class:`A310Parameters` from the reader of a whole a310-type file."""
    mass = root.table("mass")
    m = mass.number("mass_kg", low=0.0, high=1e7, low_open=True)
    xcg = mass.number("xcg_percent_mac", low=0.0, high=100.0)

    inertia = root.table("inertia")
    m_ref = inertia.number("reference_mass_kg", low=0.0, high=1e7, low_open=True)
    comps = {}
    for axis in ("Ixx", "Iyy", "Izz", "Ixz"):
        ref = inertia.number(f"{axis}_ref_kg_m2")
        slope = inertia.number(f"{axis}_slope_m2")
        comps[axis] = ref + slope * (m - m_ref)
    ixx, iyy, izz, ixz = comps["Ixx"], comps["Iyy"], comps["Izz"], comps["Ixz"]
    tensor = np.array([[ixx, 0.0, ixz], [0.0, iyy, 0.0], [ixz, 0.0, izz]])
    eig = np.linalg.eigvalsh(tensor)
    if eig.min() <= 0.0:
        raise ModelDefinitionError(
            f"{root.source}: inertia at mass {m:g} kg is not positive definite "
            f"(Ixx={ixx:g}, Iyy={iyy:g}, Izz={izz:g}, Ixz={ixz:g} kg m^2; eigenvalues {eig})"
        )
    # Triangle inequalities of a physical rigid body (principal moments).
    a, b, c = eig
    if a + b < c * (1 - 1e-12):
        raise ModelDefinitionError(
            f"{root.source}: inertia at mass {m:g} kg violates the triangle inequality of a "
            f"rigid body (principal moments {eig})"
        )

    geo = root.table("geometry")
    S = geo.number("wing_area_m2", low=0.0, high=1e4, low_open=True)
    cbar = geo.number("mean_chord_m", low=0.0, high=100.0, low_open=True)
    z_eng = geo.number("engine_offset_z_mac") * cbar
    x_ac = (geo.number("aero_center_x_at_xcg0_mac") + geo.number("aero_center_x_mac_per_percent") * xcg) * cbar
    gear_x = (geo.number("gear_x_at_xcg0_mac") + geo.number("gear_x_mac_per_percent") * xcg) * cbar
    gear_z = geo.number("gear_z_mac", low=0.0) * cbar

    eng = root.table("engine")
    k_epr = eng.number("thrust_per_epr_N", low=0.0, low_open=True)
    t_off = eng.number("thrust_offset_N")

    atm = root.table("atmosphere")
    rho = _density(atm)
    g = atm.number("gravity_m_s2", low=9.7, high=9.9)
    rho_cal = atm.number("calibration_density_kg_m3", low=0.0, high=2.0, low_open=True)

    app = root.table("approach")
    vc_app = app.number("offset_m_s") + app.number("knot_m_s", low=0.0, low_open=True) * max(
        app.number("mass_coefficient_kt", low=0.0)
        * math.sqrt((m / 1000.0) / app.number("reference_mass_t", low=0.0, low_open=True)),
        app.number("floor_kt", low=0.0),
    )

    aero_t = root.table("aerodynamics")
    aero_vals = {k: aero_t.number(k) for k in _AERO_KEYS}
    for k in ("lambda_L_per_m", "lambda_m_per_m"):
        if aero_vals[k] < 0:
            raise ModelDefinitionError(f"{root.source}: field 'aerodynamics.{k}' must be >= 0, got {aero_vals[k]}")
    aero = A310Aero(**aero_vals)

    acts = root.table("actuators")
    specs = []
    for name in ("epr", "da", "de", "dr"):
        a_t = acts.table(name)
        tau = a_t.number("time_constant_s", low=0.0, low_open=True)
        rel = a_t.boolean("limits_relative_to_trim")
        if name == "epr":
            lo, hi = a_t.number("lower"), a_t.number("upper")
            rate = a_t.number("rate_limit_per_s", low=0.0, low_open=True)
        else:
            lo = math.radians(a_t.number("lower_deg", low=-180.0, high=180.0))
            hi = math.radians(a_t.number("upper_deg", low=-180.0, high=180.0))
            rate = math.radians(a_t.number("rate_limit_deg_s", low=0.0, low_open=True))
        if not lo < hi:
            raise ModelDefinitionError(
                f"{root.source}: actuator {name!r} needs lower < upper, got [{lo:g}, {hi:g}]"
            )
        specs.append(ActuatorSpec(name, tau, lo, hi, rate, rel))

    fb = root.table("fuzzy_bounds")
    deg = math.pi / 180.0
    a_lo, a_hi = fb.interval("alpha_deg", low=-90.0, high=90.0)
    b_lo, b_hi = fb.interval("beta_deg", low=-90.0, high=90.0)
    bounds = {
        "alpha": (a_lo * deg, a_hi * deg),
        "beta": (b_lo * deg, b_hi * deg),
        "p/Va": fb.interval("p_over_Va_rad_m"),
        "q/Va": fb.interval("q_over_Va_rad_m"),
        "r/Va": fb.interval("r_over_Va_rad_m"),
        "Va": fb.interval("Va_m_s", low=0.0),
        "Vaz/Vax": fb.interval("Vaz_over_Vax"),
        "Vay/Va": fb.interval("Vay_over_Va", low=-1.0, high=1.0),
        "H_LG": fb.interval("gear_height_m", low=0.0),
    }
    if bounds["Va"][0] <= 0.0:
        raise ModelDefinitionError(
            f"{root.source}: field 'fuzzy_bounds.Va_m_s' needs a lower bound > 0 (V_a divides), "
            f"got {bounds['Va'][0]:g}"
        )

    return A310Parameters(
        mass_kg=m,
        Ixx_kg_m2=ixx,
        Iyy_kg_m2=iyy,
        Izz_kg_m2=izz,
        Ixz_kg_m2=ixz,
        xcg_fraction_mac=xcg / 100.0,
        wing_area_m2=S,
        mean_chord_m=cbar,
        engine_offset_z_m=z_eng,
        aero_center_x_m=x_ac,
        gear_x_m=gear_x,
        gear_z_m=gear_z,
        thrust_per_epr_N=k_epr,
        thrust_offset_N=t_off,
        density_kg_m3=rho,
        gravity_m_s2=g,
        calibration_density_kg_m3=rho_cal,
        approach_calibrated_airspeed_m_s=vc_app,
        aero=aero,
        actuators=ActuatorSet(tuple(specs)),
        fuzzy_bounds=bounds,
        sensors=read_sensors(root.table("sensors")) if root.has("sensors") else {},
    )
