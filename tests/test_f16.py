"""F-16 longitudinal model against the published Stevens & Lewis values
(Stevens & Lewis, Aircraft Control and Simulation, 2nd ed., 2003) and independent computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tsdesign
from tsdesign.aircraft.f16_data import FT, LBF
from tsdesign.aircraft.tables import Axis, Table1D, Table2D
from tsdesign.errors import ModelDefinitionError, OutOfValidityDomain, TrimError

DPR = 57.29578  # S&L's truncated degrees per radian


@pytest.fixture(scope="module")
def f16():
    return tsdesign.load_aircraft("f16")


@pytest.fixture(scope="module")
def model(f16):
    return f16.model()


def _printed(value: float, printed: str) -> bool:
    """``value`` agrees with a printed number to every printed digit (within
    half a unit of the last digit)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(value - float(printed)) <= 0.5 * 10.0**-decimals + 1e-12


def random_box_states(rng, n, *, alpha_deg=(-10.0, 45.0)):
    return np.column_stack([
        rng.uniform(40.0, 250.0, n),
        np.radians(rng.uniform(*alpha_deg, n)),
        rng.uniform(-0.6, 0.6, n),
        rng.uniform(-0.6, 0.9, n),
        rng.uniform(-300.0, 15000.0, n),
    ])


def random_inputs(rng, n):
    return np.column_stack([rng.uniform(0.0, 1.0, n), np.radians(rng.uniform(-25.0, 25.0, n))])


# -- published trims ----------------------------------------------------------

@pytest.mark.parametrize(
    "xcg, throttle, elevator_deg, alpha_rad",
    [(0.35, "0.1385", "-0.7588", "0.03691"), (0.30, "0.1485", "-1.931", "0.03936"),
     (0.38, "0.1325", "-0.0559", "0.03544")],
)
def test_trim_502_fps_three_cg_positions(xcg, throttle, elevator_deg, alpha_rad):
    model = tsdesign.load_aircraft("f16", overrides={"mass.xcg_mac": xcg}).model()
    tr = model.trim(airspeed_m_s=502.0 * FT, altitude_m=0.0)
    assert tr.residual <= 1e-10
    assert _printed(tr.u[0], throttle)
    assert _printed(tr.u[1] * DPR, elevator_deg)
    assert _printed(tr.x[1], alpha_rad)
    assert tr.x[3] == pytest.approx(tr.x[1], abs=1e-15)  # theta = alpha at gamma = 0
    assert tr.x[2] == 0.0


TABLE_3_6_2 = [  # V (ft/s) -> throttle, alpha (deg), elevator (deg); h = 0, xcg = 0.35
    (130, "0.816", "45.6", "20.1"), (200, "0.287", "19.7", "0.723"), (300, "0.122", "8.49", "-0.591"),
    (400, "0.108", "4.16", "-0.591"), (500, "0.137", "2.14", "-0.756"), (600, "0.200", "1.04", "-0.846"),
    (800, "0.378", "-0.045", "-0.943"),
]


@pytest.mark.parametrize("v_fps, throttle, alpha_deg, elevator_deg", TABLE_3_6_2)
def test_level_flight_vs_speed_table(model, v_fps, throttle, alpha_deg, elevator_deg):
    tr = model.trim(airspeed_m_s=v_fps * FT, altitude_m=0.0)
    assert tr.residual <= 1e-10
    assert _printed(tr.u[0], throttle)
    assert _printed(tr.x[1] * DPR, alpha_deg)
    assert _printed(tr.u[1] * DPR, elevator_deg)


def test_trim_with_flight_path_angle_and_lag_engine(f16):
    for engine in ("static", "lag"):
        m = f16.model(engine=engine)
        gamma = math.radians(-3.0)
        tr = m.trim(airspeed_m_s=150.0, altitude_m=3000.0, flight_path_angle_rad=gamma)
        f = m.derivatives(0.0, tr.x, tr.u)
        assert np.max(np.abs(f[:3])) <= 1e-10
        assert tr.x[3] - tr.x[1] == pytest.approx(gamma, abs=1e-15)
        assert f[4] == pytest.approx(150.0 * math.sin(gamma), rel=1e-12)  # h' = V sin(gamma)
        if engine == "lag":
            assert tr.x[5] == pytest.approx(float(m.tgear(tr.u[0])), rel=1e-14)
            assert abs(f[5]) <= 1e-12


def test_trim_outside_envelope_is_a_clear_error(model):
    with pytest.raises(OutOfValidityDomain, match="airspeed_m_s"):
        model.trim(airspeed_m_s=0.0, altitude_m=3000.0)
    with pytest.raises(TrimError, match="did not converge"):
        model.trim(airspeed_m_s=25.0, altitude_m=3000.0)  # far below the stall speed


def test_trim_family_matches_single_trims(model):
    Vs, hs = np.linspace(100.0, 160.0, 4), np.linspace(2000.0, 4100.0, 3)
    fam = model.trim_family(Vs, hs)
    assert fam.x.shape == (4, 3, 5) and fam.u.shape == (4, 3, 2)
    assert np.all(fam.residual <= 1e-10)
    tr = model.trim(airspeed_m_s=Vs[2], altitude_m=hs[1])
    np.testing.assert_allclose(fam.x[2, 1], tr.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fam.u[2, 1], tr.u, rtol=0, atol=1e-9)
    x_eq, u_eq = fam.nearest(np.array([Vs[2] + 1.0, 99.0]), np.array([hs[1] - 10.0, 5000.0]))
    np.testing.assert_array_equal(x_eq[0], fam.x[2, 1])
    np.testing.assert_array_equal(u_eq[1], fam.u[0, 2])


# -- engine and atmosphere -----------------------------------------------------

def test_engine_thrust_published_values(model):
    # The reference's newton values are consistent with 4.44822 N/lbf; compare in lbf.
    ref_N = np.array([-940.8919, 4659.1541, 10259.2002, 15859.2462, 21459.2922, 27059.3382, 32659.3843,
                      38259.4303, 46841.5274, 62386.4689, 77931.4105])
    h = 10000.0 * FT
    _, a = model.atmosphere(h)
    throttle = np.linspace(0.0, 1.0, 11)
    thrust_lbf = model.thrust_N(model.tgear(throttle), h, 500.0 * FT / a) / LBF
    np.testing.assert_allclose(thrust_lbf, ref_N / 4.44822, rtol=0, atol=2e-4)


def test_tgear_and_power_lag(model):
    np.testing.assert_allclose(model.tgear([0.0, 0.5, 0.77, 1.0]), [0.0, 32.47, 50.0038, 100.0], atol=1e-12)
    # (P, Pc) -> Pdot, by hand from S&L PDOT/RTAU
    cases = [((20.0, 30.0), 10.0), ((40.0, 60.0), 20.0), ((60.0, 40.0), -100.0), ((0.0, 40.0), 0.46 * 40.0),
             ((0.0, 60.0), 0.1 * 60.0), ((55.0, 80.0), 125.0)]
    for (P, Pc), expected in cases:
        assert float(model.power_rate(P, Pc)) == pytest.approx(expected, rel=1e-12)


def test_atmosphere_and_unit_conversions(f16, model):
    p = f16.params
    assert p.mass_kg == pytest.approx(9295.48, abs=0.01)
    assert p.Iyy_kg_m2 == pytest.approx(75659.5, abs=0.1)
    assert p.wing_area_m2 == pytest.approx(27.87091, abs=1e-5)
    assert p.mean_chord_m == pytest.approx(3.450336, abs=1e-6)
    assert p.gravity_m_s2 == pytest.approx(9.805416, abs=1e-6)
    rho0, a0 = model.atmosphere(0.0)
    assert rho0 == pytest.approx(1.225056, abs=1e-6)
    assert a0 == pytest.approx(1116.72 * FT, abs=0.01)
    assert a0 == pytest.approx(340.376, abs=1e-3)
    rho, a = model.atmosphere(np.array([2000.0, 3000.0, 4100.0]))
    np.testing.assert_allclose(rho, [1.0075, 0.9104, 0.8120], atol=1e-4)
    np.testing.assert_allclose(a, [332.4, 328.39, 323.9], atol=0.05)
    # the same formula in foot units
    h_ft = 20000.0
    rho_ft = 2.377e-3 * (1 - 0.703e-5 * h_ft) ** 4.14
    assert float(model.atmosphere(h_ft * FT)[0]) == pytest.approx(rho_ft * 14.59390293720636 / FT**3, rel=1e-13)
    a_ft = math.sqrt(1.4 * 1716.3 * 519 * (1 - 0.703e-5 * h_ft))
    assert float(model.atmosphere(h_ft * FT)[1]) == pytest.approx(a_ft * FT, rel=1e-13)
    assert float(model.atmosphere(40000 * FT)[1]) == pytest.approx(math.sqrt(1.4 * 1716.3 * 390) * FT, rel=1e-13)


# -- the equations ----------------------------------------------------------------

def test_body_axes_equal_wind_axes(f16, rng):
    x = random_box_states(rng, 5000)
    u = random_inputs(rng, 5000)
    for engine in ("static", "lag"):
        xe = x if engine == "static" else np.column_stack([x, rng.uniform(0, 100, x.shape[0])])
        fw = f16.model(engine=engine, equations="wind").derivatives(0.0, xe, u)
        fb = f16.model(engine=engine, equations="body").derivatives(0.0, xe, u)
        scale = np.abs(fw) + np.median(np.abs(fw), axis=0)
        assert np.max(np.abs(fw - fb) / scale) < 1e-12


def test_wind_axes_against_forces_written_out(model, rng):
    """[C] eq. (15) with L, D, M from :meth:`forces`, term by term."""
    x = random_box_states(rng, 200)
    u = random_inputs(rng, 200)
    f = model.derivatives(0.0, x, u)
    F = model.forces(x, u)
    p = model.params
    m, g = p.mass_kg, p.gravity_m_s2
    V, a, q, th = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    Vdot = (F["thrust_N"] * np.cos(a) - F["drag_N"] - m * g * np.sin(th - a)) / m
    adot = (-F["thrust_N"] * np.sin(a) - F["lift_N"] + m * g * np.cos(th - a) + m * V * q) / (m * V)
    np.testing.assert_allclose(f[:, 0], Vdot, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f[:, 1], adot, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f[:, 2], F["pitch_moment_N_m"] / p.Iyy_kg_m2, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(f[:, 3], q, rtol=0, atol=0)
    np.testing.assert_allclose(f[:, 4], V * np.sin(th - a), rtol=1e-14, atol=1e-12)


def test_aero_build_up_by_hand(model):
    """One point written out from the S&L tables: alpha = 7.5 deg, de = -6 deg."""
    V, q = 150.0, 0.1
    alpha, de = 7.5 / DPR, -6.0 / DPR
    cq = 0.5 * model.params.mean_chord_m * q / V
    cx_tab = 0.5 * (0.5 * (-0.021 - 0.004) + 0.5 * (0.016 + 0.032))  # CX(5..10, -12..0) at the centre
    cz_tab = 0.5 * (-0.416 - 0.731)
    cm_tab = 0.5 * (0.5 * (0.110 - 0.005) + 0.5 * (0.110 - 0.006))
    cz = cz_tab - 0.19 * (-6.0) / 25.0 + cq * 0.5 * (-31.4 - 31.2)
    cx = cx_tab + cq * 0.5 * (1.34 + 2.08)
    cm = cm_tab + cq * 0.5 * (-5.26 - 6.11)  # xcg = xcg_ref: no c.g. term
    got = model.aero_coefficients(np.array(alpha), np.array(q), np.array(V), np.array(de))
    np.testing.assert_allclose(got, [cx, cz, cm], rtol=1e-12, atol=1e-15)
    # an aft c.g. adds CZ (xcg_ref - xcg): nose-up when CZ < 0
    aft = tsdesign.load_aircraft("f16", overrides={"mass.xcg_mac": 0.40}).model()
    cm_aft = aft.aero_coefficients(np.array(alpha), np.array(q), np.array(V), np.array(de))[2]
    assert float(cm_aft) == pytest.approx(cm + cz * (0.35 - 0.40), rel=1e-12)
    assert cm_aft > cm


def test_scalar_path_equals_batch_path(f16, rng):
    for engine in ("static", "lag"):
        m = f16.model(engine=engine)
        x = random_box_states(rng, 300, alpha_deg=(-14.9, 49.9))
        if engine == "lag":
            x = np.column_stack([x, rng.uniform(0, 100, 300)])
        u = np.column_stack([rng.uniform(-0.1, 1.1, 300), np.radians(rng.uniform(-30, 30, 300))])
        batch = m.derivatives(0.0, x, u)
        single = np.array([m.derivatives(0.0, a, b) for a, b in zip(x, u, strict=True)])
        np.testing.assert_allclose(single, batch, rtol=1e-13, atol=1e-13)


def test_states_outside_the_envelope_raise(model):
    x = np.array([150.0, 0.05, 0.0, 0.05, 3000.0])
    u = np.array([0.3, 0.0])
    for col, value, name in [(0, 0.0, "V"), (0, -5.0, "V"), (1, math.radians(60), "alpha"), (4, 20000.0, "h"),
                             (0, math.nan, "V")]:
        bad = x.copy()
        bad[col] = value
        for xx, uu in ((bad, u), (bad[None], u[None])):
            with pytest.raises(OutOfValidityDomain, match=name) as info:
                model.derivatives(0.0, xx, uu)
            assert info.value.variable == name
    with pytest.raises(ValueError, match="finite"):
        model.derivatives(0.0, x, np.array([math.nan, 0.0]))
    # one bad row in a batch is enough
    batch = np.repeat(x[None], 10, axis=0)
    batch[7, 1] = math.radians(-20.0)
    with pytest.raises(OutOfValidityDomain, match="alpha"):
        model.derivatives(0.0, batch, np.repeat(u[None], 10, axis=0))


def test_no_wind_in_the_longitudinal_model(model):
    with pytest.raises(ValueError, match="no wind"):
        model.derivatives(0.0, np.array([150.0, 0.05, 0.0, 0.05, 3000.0]), np.array([0.3, 0.0]), np.zeros(3))


# -- look-up rule ------------------------------------------------------------

def _sl_lookup_1d(table, alpha_deg):
    """The Stevens & Lewis index rule, written out as in the book."""
    s = 0.2 * alpha_deg
    k = int(math.trunc(s))
    k = min(max(k, -1), 8)
    da = s - k
    el = k + int(math.trunc(1.1 * math.copysign(1.0, da))) if da != 0 else k + 1
    a = {i - 2: v for i, v in enumerate(table)}  # index -2 .. 9 as in the Fortran
    return a[k] + abs(da) * (a[el] - a[k])


def _sl_lookup_2d(table, alpha_deg, de_deg):
    s = 0.2 * alpha_deg
    k = min(max(int(math.trunc(s)), -1), 8)
    da = s - k
    el = k + int(math.trunc(1.1 * math.copysign(1.0, da))) if da != 0 else k + 1
    s2 = de_deg / 12.0
    m = min(max(int(math.trunc(s2)), -1), 1)
    de = s2 - m
    n = m + int(math.trunc(1.1 * math.copysign(1.0, de))) if de != 0 else m + 1

    def a(i, j):
        return table[i + 2][j + 2]

    v = a(k, m) + abs(da) * (a(el, m) - a(k, m))
    w = a(k, n) + abs(da) * (a(el, n) - a(k, n))
    return v + (w - v) * abs(de)


def test_lookup_matches_the_book_rule_at_and_beyond_breakpoints(model):
    t = model.params.tables
    alphas = [-15.0, -12.5, -10.0, -7.0, -5.0, 0.0, 2.5, 5.0, 17.3, 40.0, 44.9, 45.0, 47.5, 50.0]
    des = [-30.0, -25.0, -24.0, -13.0, -12.0, 0.0, 6.0, 12.0, 24.0, 25.0, 30.0]
    cz = t.CZ.values.tolist()
    cx = t.CX.values.tolist()
    for a in alphas:
        assert float(t.CZ(a)) == pytest.approx(_sl_lookup_1d(cz, a), rel=1e-14, abs=1e-15)
        assert t.CZ.scalar(a) == pytest.approx(_sl_lookup_1d(cz, a), rel=1e-14, abs=1e-15)
        for d in des:
            assert float(t.CX(a, d)) == pytest.approx(_sl_lookup_2d(cx, a, d), rel=1e-13, abs=1e-15)
    # exactly on breakpoints the table value comes back; beyond the ends it is
    # extrapolated linearly, not clamped as numpy.interp would
    np.testing.assert_array_equal(t.CZ(np.arange(-10.0, 46.0, 5.0)), t.CZ.values)
    assert float(t.CZ(50.0)) == pytest.approx(-2.229 + (-2.229 + 2.248), rel=1e-14)
    assert float(t.CZ(50.0)) != np.interp(50.0, np.arange(-10, 46, 5), t.CZ.values)
    assert float(t.CX(0.0, 25.0)) == pytest.approx(-0.076 + (1.0 / 12.0) * (-0.076 + 0.039), rel=1e-13)


def test_thrust_altitude_axis_clamps_below_sea_level(model):
    t = model.params.tables.thrust_military
    assert float(t(-200.0, 0.5)) == float(t(0.0, 0.5))
    above = float(t(55000 * FT, 0.0))  # extrapolates from 40 000-50 000 ft
    assert above == pytest.approx((1400 + 0.5 * (1400 - 2450)) * LBF, rel=1e-12)


def test_table_construction_errors():
    with pytest.raises(ValueError, match="increasing"):
        Axis(np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="values"):
        Table1D(Axis(np.array([0.0, 1.0])), np.array([1.0, 2.0, 3.0]))
    with pytest.raises(ValueError, match="shape"):
        Table2D(Axis(np.array([0.0, 1.0])), Axis(np.array([0.0, 1.0, 2.0])), np.zeros((2, 2)))
    nonuniform = Table1D(Axis(np.array([0.0, 1.0, 3.0])), np.array([0.0, 1.0, 5.0]))
    np.testing.assert_allclose(nonuniform(np.array([-1.0, 0.5, 2.0, 4.0])), [-1.0, 0.5, 3.0, 7.0])
    assert nonuniform.scalar(2.0) == 3.0 and nonuniform.scalar(4.0) == 7.0


# -- linearisation ------------------------------------------------------------

def test_linearize_matches_a_richardson_reference(model):
    tr = model.trim(airspeed_m_s=150.0, altitude_m=3000.0)
    x, u = tr.x.copy(), tr.u.copy()
    x[1] += 0.01  # away from the 5-deg breakpoints
    A, B = model.linearize(x, u)
    z = np.concatenate([x, u])

    def f(zz):
        return model.derivatives(0.0, zz[:5], zz[5:])

    J = np.empty((5, 7))
    for i in range(7):
        h = 1e-3 * max(1.0, abs(z[i]))
        e = np.zeros(7)
        e[i] = h
        d1 = (f(z + e) - f(z - e)) / (2 * h)
        d2 = (f(z + 2 * e) - f(z - 2 * e)) / (4 * h)
        J[:, i] = (4 * d1 - d2) / 3  # Richardson: O(h^4)
    np.testing.assert_allclose(np.hstack([A, B]), J, rtol=1e-6, atol=1e-8)


def test_linearize_policy_at_a_table_breakpoint(model):
    tr = model.trim(airspeed_m_s=150.0, altitude_m=3000.0)
    x, u = tr.x.copy(), tr.u.copy()
    x[1] = 5.0 / DPR  # on a breakpoint of every alpha table
    x[3] = x[1]
    Ac, _ = model.linearize(x, u)
    Ar, _ = model.linearize(x, u, side="right")
    Al, _ = model.linearize(x, u, side="left")
    assert not np.allclose(Ar[:, 1], Al[:, 1])  # the slope really jumps there
    np.testing.assert_allclose(Ac[:, 1], 0.5 * (Ar[:, 1] + Al[:, 1]), rtol=1e-6, atol=1e-8)
    # each one-sided slope equals the central slope just inside its piece
    xr, xl = x.copy(), x.copy()
    xr[1] += 1e-3
    xl[1] -= 1e-3
    # q' and alpha' depend on alpha through the tables and smooth trig only
    np.testing.assert_allclose(Ar[2, 1], model.linearize(xr, u)[0][2, 1], rtol=2e-2)
    np.testing.assert_allclose(Al[2, 1], model.linearize(xl, u)[0][2, 1], rtol=2e-2)
    with pytest.raises(ValueError, match="side"):
        model.linearize(x, u, side="middle")


def test_batched_linearize_equals_pointwise(model, rng):
    x = random_box_states(rng, 20)
    u = random_inputs(rng, 20)
    A, B = model.linearize(x, u)
    assert A.shape == (20, 5, 5) and B.shape == (20, 5, 2)
    for k in (0, 7, 19):
        a, b = model.linearize(x[k], u[k])
        np.testing.assert_allclose(A[k], a, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(B[k], b, rtol=1e-12, atol=1e-12)


def test_open_loop_unstable_in_the_papers_box(model):
    """At xcg = 0.35 the airframe has a real unstable pole ~ +0.1 to +0.15 at low
    alpha (below the 5-deg breakpoint) in the box of [C] §3.2."""
    fam = model.trim_family(np.linspace(140.0, 160.0, 3), np.linspace(2000.0, 4100.0, 3))
    assert np.all(fam.x[..., 1] < np.radians(5.0))
    A, _ = model.linearize(fam.x.reshape(-1, 5), fam.u.reshape(-1, 2))
    for a in A:
        ev = np.linalg.eigvals(a)
        k = np.argmax(ev.real)
        assert 0.1 < ev[k].real < 0.16 and ev[k].imag == 0.0


# -- data file ---------------------------------------------------------------

def test_loader_rejects_bad_f16_data(tmp_path):
    with pytest.raises(ModelDefinitionError, match="envelope.airspeed_m_s"):
        tsdesign.load_aircraft("f16", overrides={"envelope.airspeed_m_s": [0.0, 300.0]})
    with pytest.raises(ModelDefinitionError, match="mass.xcg_mac"):
        tsdesign.load_aircraft("f16", overrides={"mass.xcg_mac": 1.5})
    with pytest.raises(ModelDefinitionError, match="tables_file"):
        tsdesign.load_aircraft("f16", overrides={"aircraft.tables_file": "nope.toml"})
    src = tsdesign.load_aircraft("f16").source
    tables = (src.parent / "f16_tables.toml").read_text()
    (tmp_path / "f16.toml").write_text(src.read_text())
    (tmp_path / "f16_tables.toml").write_text(tables.replace("values = [    -8.8,", "values = [", 1))
    with pytest.raises(ModelDefinitionError, match="CZq.values"):
        tsdesign.load_aircraft(tmp_path / "f16.toml")
    (tmp_path / "f16_tables.toml").write_text(tables + "\n[Cnr]\nvalues = [1.0]\n")
    with pytest.raises(ModelDefinitionError, match="unknown field"):
        tsdesign.load_aircraft(tmp_path / "f16.toml")


def test_actuators_and_lag_free_throttle(model):
    act = model.actuators
    assert act.names == ("throttle", "elevator")
    tr = model.trim(airspeed_m_s=150.0, altitude_m=3000.0)
    cmd = np.array([1.7, tr.u[1]])  # throttle command above its limit
    res = tsdesign.simulate(model, tr.x, 1.0, dt=0.01, method="rk4", inputs=cmd, actuators=True)
    assert np.all(res.u[:, 0] == 1.0)  # clipped, no lag
    assert np.all(res.u_command[:, 0] == 1.7)
    res = tsdesign.simulate(model, tr.x, 0.5, dt=0.005, method="rk4",
                            inputs=np.array([tr.u[0], tr.u[1] + math.radians(10.0)]), actuators=True)
    rate = np.diff(res.u[:, 1]) / 0.005
    assert np.max(np.abs(rate)) <= math.radians(60.0) * (1 + 1e-9)  # the servo's rate limit
    assert res.u[-1, 1] == pytest.approx(tr.u[1] + math.radians(10.0), abs=math.radians(0.5))


def test_power_lag_settles_on_tgear(f16):
    m = f16.model(engine="lag")
    tr = m.trim(airspeed_m_s=150.0, altitude_m=3000.0)
    res = tsdesign.simulate(m, tr.x, 20.0, dt=0.01, method="rk4", inputs=np.array([0.6, tr.u[1]]))
    power = res.state("power")
    assert power[-1] == pytest.approx(float(m.tgear(0.6)), abs=0.05)
    assert np.all(np.diff(power) >= -1e-12)  # rises monotonically towards the command
