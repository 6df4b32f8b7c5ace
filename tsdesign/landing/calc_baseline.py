"""The benchmark's own autoland: the classical fixed-gain law of [CALC] §5
(docs/a310_benchmark.md §7), as a law block of the closed loop with states of its own
(:class:`~tsdesign.sim.loop.DynamicLaw`).

Every signal is a deviation from the run's start trim (subscript 0) and is one the benchmark
measures (:data:`~.protocol.MEASURED_SIGNALS`):

* glide coupler: vz_c = −0.13 sat(ΔZ, ±15 m), vc_c = 0;                       (B1)
* longitudinal inner loop, e = (vc_c − ΔVc, vz_c − ΔVz) integrated:
  [ΔEPR, δe] = H_LON (vc_c, vz_c) + K_LON [∫e_c, ∫e_z, ΔVc, ΔVz, Δq, ΔNz];        (B2)
* localizer coupler: φ_c = −(0.0006 ΔY + 0.012 V_g χ), ny_c = 0;              (B3)
* lateral inner loop, e = (ny_c − ΔNy, φ_c − Δφ) integrated:
  [δa, δr] = H_LAT (ny_c, φ_c) + K_LAT [∫e_ny, ∫e_φ, ΔNy, Δp, Δr, Δφ];          (B4)
* flare below H_LG = 15 m: the longitudinal commands held at their value there (a first-order
  track-and-hold of time constant :data:`HOLD_TRACKING_S` that stops tracking), the integrators
  stopped, and the elevator adds 0.018 (V_z + 0.75) (a sink-rate hold towards −0.75 m/s);   (B5)
* decrab below H_LG = 9 m: ny_c = 5 ψ (the heading to the runway axis), φ_c = 0.            (B6)

Units (the gains' published values read in SI): angles and surfaces in rad, rates in rad/s,
speeds in m/s, deviations in m, load factors in g, EPR dimensionless; positive δe trailing
edge down, δa and δr with the A310 model's signs (Cl_δa < 0, Cn_δr < 0), V_z and ΔZ positive
up, ΔY, χ and ψ positive to the right.  The sensors: calibrated airspeed V_c = V_a √(ρ/ρ_cal)
(the model's), the inertial vertical speed, ground speed and track angle of the flight
model's velocity, the load factors from its specific force (its accelerometers),
N = (V̇_b + ω × V_b − g_b)/g with N_z positive up, the radio altimeter's gear height, and ΔY,
ΔZ from the ILS receiver's currents when the loop has one (its noise and LOC bias), else the
true deviations from the glide path of the guidance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..sim.loop import DynamicLaw
from .touchdown import sink_rate_of

__all__ = ["CALC_BASELINE_GAINS", "CalcBaseline", "CalcBaselineLaw", "FLARE_HEIGHT_M", "DECRAB_HEIGHT_M",
           "FLARE_HOLDS", "HOLD_TRACKING_S", "NY_SIGN", "SIGNALS"]

# [CALC] §5's published gains
CALC_BASELINE_GAINS = {
    "K_LON": ((-0.0005, 0.0113, -0.0279, -0.0222, 0.0, 0.0), (0.0100, -0.0344, -0.0185, 0.1296, 4.1864, 0.1198)),
    "H_LON": ((0.0, -0.0015), (0.0, 0.0056)),
    "K_LAT": ((-0.2892, -0.4220, -0.3183, 1.1855, -1.6355, 1.9629),
              (0.1111, -0.1029, -0.2264, -0.3743, 2.0005, 0.0996)),
    "H_LAT": ((0.0, 0.0570), (0.1020, 0.0)),
    "glide_gain_1_s": 0.13, "glide_saturation_m": 15.0, "localizer_gain_rad_m": 0.0006,
    "track_gain_rad_s_m": 0.012, "flare_gain_rad_s_m": 0.018, "flare_sink_m_s": 0.75, "decrab_gain": 5.0,
}
FLARE_HEIGHT_M = 15.0   # (B5)
DECRAB_HEIGHT_M = 9.0   # (B6)
NY_SIGN = -1.0  # the benchmark's N_y positive to the left (module docstring)
HOLD_TRACKING_S = 0.1   # the track-and-hold's time constant above the flare height (not published: chosen short)

_STATES = ("int_e_vc", "int_e_vz", "int_e_ny", "int_e_phi", "hold_a", "hold_b")
# the measured signals the law reads ([CALC] §4), as CalcBaselineLaw.signals names them: body rates, bank, heading,
# load factors (g), inertial vertical and ground speeds, track angle, the calibrated airspeed's deviation from the
# trim's, the radio altimeter's gear height, the ILS deviations in m
SIGNALS = ("p", "q", "r", "phi", "psi", "n_y", "n_z", "v_z", "v_g", "chi", "dv_c", "h_lg", "dY", "dZ")
# (B5)'s two readings of "the longitudinal commands are frozen": "commands", the couplers' commands (vz_c) held
# and the inner loop kept on, ΔEPR held (hold_a: vz_c, hold_b: ΔEPR); "outputs", the inner loop's outputs
# [ΔEPR, δe] held and its integrators stopped (hold_a: ΔEPR, hold_b: δe)
FLARE_HOLDS = ("commands", "outputs")
_NEED = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y", "x")


class _NotSynthesised:
    value = "not synthesised (published gains)"


@dataclass(frozen=True)
class CalcBaseline:
    """The benchmark's baseline as a landing bundle's design (no synthesis: its gains are
    published); :func:`~.flight.fly_landing` builds each run's :class:`CalcBaselineLaw` from it."""

    name: str = "CALC baseline (classical autoland of the benchmark)"
    flare_holds: str = "commands"  # FLARE_HOLDS
    condition: str = "none: a classical fixed-gain law with published gains ([CALC] section 5)"
    certifies: str = ("nothing (no LMI certificate; its margins are those of its landing loop linearised along the "
                      "approach, landing.linearized)")
    gamma: float = float("nan")
    r: str = "-"

    @property
    def constraints(self) -> dict:
        return {}

    @property
    def status(self) -> _NotSynthesised:
        return _NotSynthesised()

    def as_dict(self) -> dict:
        """The law as data (results.json)."""
        return {"kind": "calc", "name": self.name, "gains": dict(CALC_BASELINE_GAINS),
                "flare_height_m": FLARE_HEIGHT_M, "decrab_height_m": DECRAB_HEIGHT_M,
                "hold_tracking_s": HOLD_TRACKING_S, "flare_holds": self.flare_holds, "ny_sign": NY_SIGN}

    def save(self, folder) -> None:
        """Write the law's record (its gains) as ``folder.json``."""
        import json
        from pathlib import Path

        Path(f"{folder}.json").write_text(json.dumps(self.as_dict(), indent=1))


@dataclass
class CalcBaselineLaw(DynamicLaw):
    """(B1)–(B6) for R runs (module docstring).

    plant : the runs' flight model (6-DOF runway frame; its gear height, air density and gravity)
    x_trim, u_trim : (R, n), (R, m) the start trims
    wind_trim : (R, 3) the mean wind of the trim (its airspeed, V_c0)
    path : the runs' guidance (its glide path's height, for ΔZ without an ILS block)
    ils : the runs' ILS receiver (:class:`~.ils.ILSReceiver`), or None
    """

    plant: object
    x_trim: np.ndarray
    u_trim: np.ndarray
    wind_trim: np.ndarray
    path: object
    ils: object | None = None
    name: str = "CALC baseline (classical autoland of the benchmark)"
    flare_holds: str = "commands"  # FLARE_HOLDS: what (B5) holds

    controller_states = len(_STATES)
    controller_state_names = _STATES
    state_names = ()
    premise_names = ()

    def __post_init__(self) -> None:
        names = tuple(self.plant.state_names)
        missing = [k for k in _NEED if k not in names]
        if missing:
            raise InvalidInput(f"the CALC baseline flies the 6-DOF runway-frame model; the plant lacks {missing}")
        if self.flare_holds not in FLARE_HOLDS:
            raise InvalidInput(f"flare_holds must be one of {FLARE_HOLDS}, got {self.flare_holds!r}")
        if tuple(self.plant.input_names) != ("epr", "da", "de", "dr"):
            raise InvalidInput(f"the CALC baseline commands (epr, da, de, dr), the plant's inputs are "
                               f"{tuple(self.plant.input_names)}")
        self._i = {k: names.index(k) for k in _NEED}
        self.x_trim = np.atleast_2d(np.asarray(self.x_trim, float))
        self.u_trim = np.atleast_2d(np.asarray(self.u_trim, float))
        self.wind_trim = np.atleast_2d(np.asarray(self.wind_trim, float))
        P = self.plant.full.params
        self._vc = np.sqrt(np.asarray(P.density_kg_m3, float) / np.asarray(P.calibration_density_kg_m3, float))
        self._g = np.asarray(P.gravity_m_s2, float)
        x0 = self.x_trim
        self._va0 = self._airspeed(x0, self.wind_trim)
        th0, ph0 = x0[:, self._i["theta"]], x0[:, self._i["phi"]]
        # the trim is steady: its specific force is -g_b, N_z0 = cos(phi0) cos(theta0), N_y0 = -sin(phi0) cos(theta0)
        self._nz0, self._ny0 = np.cos(ph0) * np.cos(th0), -NY_SIGN * np.sin(ph0) * np.cos(th0)
        self._vz0 = self._vertical_speed(x0)
        G = CALC_BASELINE_GAINS
        self._klon, self._hlon = np.array(G["K_LON"]), np.array(G["H_LON"])
        self._klat, self._hlat = np.array(G["K_LAT"]), np.array(G["H_LAT"])

    @property
    def runs(self) -> int:
        return self.x_trim.shape[0]

    def take(self, idx: np.ndarray) -> CalcBaselineLaw:
        idx = np.asarray(idx)
        new = object.__new__(CalcBaselineLaw)
        new.__dict__.update(self.__dict__)
        new.plant = self.plant.take(idx)
        for k in ("x_trim", "u_trim", "wind_trim", "_va0", "_nz0", "_ny0", "_vz0"):
            setattr(new, k, getattr(self, k)[idx])
        for k in ("_vc", "_g"):
            v = getattr(self, k)
            setattr(new, k, v[idx] if v.ndim else v)
        new.path = self.path.take(idx)
        new.ils = None if self.ils is None else self.ils.take(idx)
        return new

    def as_rows(self) -> dict[str, np.ndarray]:
        """The law's numbers per run and its constants (the compiled landing loop's packing):
        ``rows`` (R, 6) = (V_a0, N_z0, N_y0, V_z0, √(ρ/ρ_cal), g), ``x_trim``, ``u_trim``, the four gain
        matrices, ``constants`` = (glide gain, glide saturation, localizer gain, track gain, flare gain,
        flare sink, decrab gain, flare height, decrab height, hold tracking time, N_y sign) and
        ``flare_holds``."""
        R = self.runs
        G = CALC_BASELINE_GAINS
        rows = np.stack([np.broadcast_to(np.asarray(v, float), (R,)) for v in
                         (self._va0, self._nz0, self._ny0, self._vz0, self._vc, self._g)], axis=1)
        constants = np.array([G["glide_gain_1_s"], G["glide_saturation_m"], G["localizer_gain_rad_m"],
                              G["track_gain_rad_s_m"], G["flare_gain_rad_s_m"], G["flare_sink_m_s"],
                              G["decrab_gain"], FLARE_HEIGHT_M, DECRAB_HEIGHT_M, HOLD_TRACKING_S, NY_SIGN])
        return {"rows": rows, "x_trim": self.x_trim, "u_trim": self.u_trim, "K_LON": self._klon, "H_LON": self._hlon,
                "K_LAT": self._klat, "H_LAT": self._hlat, "constants": constants, "flare_holds": self.flare_holds}

    def initial(self, x_trim: np.ndarray, u_trim: np.ndarray) -> np.ndarray:
        """The integrators and holds at the start: zero (every deviation is zero at the trim)."""
        return np.zeros((np.atleast_2d(x_trim).shape[0], len(_STATES)))

    def _airspeed(self, x: np.ndarray, wind: np.ndarray | None) -> np.ndarray:
        """V_a of states x (R, n) in the NED wind (R, 3): the flight model's own air data (its eq. (16))."""
        X, _ = self.plant.embed_with_x(x, np.zeros((x.shape[0], 4)))
        return self.plant.full.air_data(X, np.zeros((x.shape[0], 3)) if wind is None else wind)["Va"]

    def deviations(self, t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ΔY, ΔZ) [m]: from the ILS receiver's currents (its noise, bias and calibration) or, without
        one, the true lateral deviation and height above the glide path."""
        i = self._i
        if self.ils is None:
            return x[:, i["y"]], x[:, i["h"]] - self.path.path_height(x[:, i["x"]])
        return self.ils.deviations_m(t, x)

    def signals(self, t, x, xdot, wind) -> dict[str, np.ndarray]:
        """The measured signals the law reads (:data:`SIGNALS`, each (R,)) at the true states x,
        the plant's derivative xdot and the wind (module docstring's sensors)."""
        i, g = self._i, self._g
        p, q, rr, phi, theta, psi = (x[:, i[k]] for k in ("p", "q", "r", "phi", "theta", "psi"))
        u, v, w = x[:, i["u"]], x[:, i["v"]], x[:, i["w"]]
        vd, wd = xdot[:, i["v"]], xdot[:, i["w"]]
        # specific force / g (the accelerometers): V̇ + ω × V − g_b
        ny = NY_SIGN * ((vd + rr * u - p * w) / g - np.sin(phi) * np.cos(theta))
        nz = -((wd + p * v - q * u) / g - np.cos(phi) * np.cos(theta))
        vz = xdot[:, i["h"]]                                   # inertial vertical speed, up positive
        vx, vy = xdot[:, i["x"]], xdot[:, i["y"]]
        vg, chi = np.hypot(vx, vy), np.arctan2(vy, vx)         # ground speed and track to the runway axis
        d_vc = self._vc * (self._airspeed(x, wind) - self._va0)
        dy, dz = self.deviations(t, x)
        return {"p": p, "q": q, "r": rr, "phi": phi, "psi": psi, "n_y": ny, "n_z": nz, "v_z": vz, "v_g": vg,
                "chi": chi, "dv_c": d_vc, "h_lg": self.plant.ground_clearance_m(x), "dY": dy, "dZ": dz}

    def control(self, s: dict[str, np.ndarray], xc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u_cmd, ẋ_c) of (B1)–(B6) from the measured signals ``s`` (:meth:`signals`) and the law's states."""
        i = self._i
        x0 = self.x_trim
        p, q, rr, phi, psi = s["p"], s["q"], s["r"], s["phi"], s["psi"]
        ny, nz, vz, vg, chi = s["n_y"], s["n_z"], s["v_z"], s["v_g"], s["chi"]
        d_vc, hlg, dy, dz = s["dv_c"], s["h_lg"], s["dY"], s["dZ"]
        d_vz = vz - self._vz0
        G = CALC_BASELINE_GAINS
        # (B1), (B2); (B5) below the flare height
        flare = hlg <= FLARE_HEIGHT_M
        vz_c_live = -G["glide_gain_1_s"] * np.clip(dz, -G["glide_saturation_m"], G["glide_saturation_m"])
        hold_a, hold_b = xc[:, 4], xc[:, 5]
        if self.flare_holds == "commands":  # the couplers' commands held, the inner loop on
            vz_c = np.where(flare, hold_a, vz_c_live)
        else:  # "outputs": the inner loop's outputs held
            vz_c = vz_c_live
        vc_c = np.zeros_like(vz_c)
        e_c, e_z = vc_c - d_vc, vz_c - d_vz
        lon_in = np.stack([xc[:, 0], xc[:, 1], d_vc, d_vz, q - x0[:, i["q"]], nz - self._nz0], axis=1)
        lon = np.stack([vc_c, vz_c], axis=1) @ self._hlon.T + lon_in @ self._klon.T
        flare_de = G["flare_gain_rad_s_m"] * (vz + G["flare_sink_m_s"])
        if self.flare_holds == "commands":
            epr = np.where(flare, hold_b, lon[:, 0])
            de = lon[:, 1] + np.where(flare, flare_de, 0.0)
            tracked = (vz_c_live, lon[:, 0])
            stop = np.zeros_like(flare)
        else:
            epr = np.where(flare, hold_a, lon[:, 0])
            de = np.where(flare, hold_b + flare_de, lon[:, 1])
            tracked = (lon[:, 0], lon[:, 1])
            stop = flare
        # (B3), (B4), (B6)
        decrab = hlg <= DECRAB_HEIGHT_M
        phi_c = np.where(decrab, 0.0, -(G["localizer_gain_rad_m"] * dy + G["track_gain_rad_s_m"] * vg * chi))
        ny_c = np.where(decrab, G["decrab_gain"] * psi, 0.0)
        d_ny, d_phi = ny - self._ny0, phi - x0[:, i["phi"]]
        lat_in = np.stack([xc[:, 2], xc[:, 3], d_ny, p - x0[:, i["p"]], rr - x0[:, i["r"]], d_phi], axis=1)
        lat = np.stack([ny_c, phi_c], axis=1) @ self._hlat.T + lat_in @ self._klat.T
        u_cmd = self.u_trim + np.stack([epr, lat[:, 0], de, lat[:, 1]], axis=1)
        holds = [np.where(flare, 0.0, (tr - hd) / HOLD_TRACKING_S) for tr, hd in zip(tracked, (hold_a, hold_b),
                                                                                    strict=True)]
        dxc = np.stack([np.where(stop, 0.0, e_c), np.where(stop, 0.0, e_z), ny_c - d_ny, phi_c - d_phi, *holds], axis=1)
        return u_cmd, dxc

    def evaluate(self, t, x, x_seen, xdot, wind, xc, r):
        """(u_cmd, ẋ_c) of (B1)–(B6) (module docstring): :meth:`control` of :meth:`signals`."""
        return self.control(self.signals(t, x, xdot, wind), xc)

    def _vertical_speed(self, x0: np.ndarray) -> np.ndarray:
        """The inertial vertical speed (up positive) of states x0 (R, n): minus their sink rate."""
        return -sink_rate_of(x0, self.plant.state_names)

    def as_dict(self) -> dict:
        """The law as data (results.json)."""
        return CalcBaseline(self.name, self.flare_holds).as_dict()
