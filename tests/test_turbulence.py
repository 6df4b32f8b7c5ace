"""Dryden turbulence (tsdesign.landing.turbulence): the closed-form discretisation against
Van Loan's exponential, the samples' correlation against the Dryden formulas (exactly, from
the recursion's own covariance, and statistically from a long series), the low-altitude
scales, the Gauss–Markov recursion of one series (compiled) against the same arithmetic on
Python floats and against the batch's rows, the mean-wind frame, the stacked field against
each run's interpolated by hand, and a batched closed loop driven by a time-varying wind against
the single-run runtime."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from tsdesign.landing.benchmark import FT_M, KT_M_S
from tsdesign.landing.turbulence import (
    INTENSITIES_W20_M_S,
    Turbulence,
    _discretise,
    _discretise_dryden,
    _second_order,
    dryden_correlation,
    dryden_scales,
    dryden_series,
    gauss_markov,
    unit_processes,
)


def test_the_closed_form_discretisation_is_van_loans_exponential():
    T = np.array([0.046, 0.15, 0.5, 1.0, 3.0, 4.6])  # the landing's range: 10 ft to 1000 ft at 66 m/s
    A, B, _ = _second_order(T)
    for dt in (0.0125, 0.05):
        P1, Q1 = _discretise(A, B, dt)
        P2, Q2 = _discretise_dryden(T, dt)
        np.testing.assert_allclose(P2, P1, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(Q2, Q1, rtol=1e-9, atol=1e-12 * np.abs(Q1).max())


@pytest.mark.parametrize("T", [0.1, 0.7, 4.0])
def test_the_samples_have_exactly_the_dryden_correlation(T):
    """For a constant scale the recursion's stationary covariance P (discrete Lyapunov
    equation) gives C Φ^k P Cᵀ = (1 − kΔt/(2T)) e^{−kΔt/T}, and the stationary state the
    recursion starts from is that P; u's AR(1) coefficient is e^{−Δt/T}."""
    dt = 0.05
    A, B, C = _second_order(np.array([T]))
    Phi, Q = _discretise_dryden(np.array([T]), dt)
    P = scipy.linalg.solve_discrete_lyapunov(Phi[0], Q[0])
    P_c = scipy.linalg.solve_continuous_lyapunov(A[0], -np.outer(B[0], B[0]))
    np.testing.assert_allclose(P, P_c, rtol=1e-9, atol=1e-12 / T**3)
    np.testing.assert_allclose(P_c, np.diag([1 / (4 * T), 1 / (4 * T**3)]), rtol=1e-12, atol=1e-12 / T**3)
    for k in (0, 1, 3, 10, 40):
        got = C[0] @ np.linalg.matrix_power(Phi[0], k) @ P @ C[0]
        assert got == pytest.approx(float(dryden_correlation(k * dt, T, "w")), rel=1e-9, abs=1e-12)
    assert math.exp(-dt / T) ** 7 == pytest.approx(float(dryden_correlation(7 * dt, T, "u")), rel=1e-12)


def test_a_long_series_has_unit_variance_and_the_dryden_correlation():
    T, dt, K = 0.5, 0.05, 60000
    x = unit_processes(np.full((K + 1, 3), T), dt, np.random.default_rng(5))
    # 60 000 samples, correlation time ~ 10 samples: the sample variance is within a few % of 1
    np.testing.assert_allclose(x.var(axis=0), 1.0, atol=0.06)
    for lag in (2, 10, 20):
        r = np.mean(x[:-lag] * x[lag:], axis=0)
        want = [dryden_correlation(lag * dt, T, c) for c in "uvw"]
        np.testing.assert_allclose(r, want, atol=0.06)
    assert abs(np.mean(x[:, 0] * x[:, 2])) < 0.05  # the components are independent


def test_the_low_altitude_scales_and_intensities():
    L_u, L_v, L_w, s_u, s_v, s_w = dryden_scales(np.array([1000 * FT_M, 20 * FT_M, 1.0]), 30 * KT_M_S)
    # at 1000 ft the model meets the high-altitude one: all lengths 1000 ft, isotropic intensities
    assert L_u[0] == pytest.approx(1000 * FT_M) and L_w[0] == pytest.approx(1000 * FT_M)
    assert s_u[0] == pytest.approx(s_w[0])
    # at 20 ft: L_w = 20 ft, L_u = 20/(0.177 + 0.000823*20)^1.2 ft, sigma_w = 0.1 W20 (moderate: 30 kt)
    assert L_w[1] == pytest.approx(20 * FT_M)
    assert L_u[1] == pytest.approx(20 * FT_M / (0.177 + 0.000823 * 20) ** 1.2)
    assert s_w[1] == pytest.approx(3.0 * KT_M_S) and s_u[1] == pytest.approx(s_w[1] / (0.177 + 0.01646) ** 0.4)
    assert L_w[2] == pytest.approx(10 * FT_M)  # clamped at 10 ft
    assert np.array_equal(L_u, L_v) and np.array_equal(s_u, s_v)
    assert INTENSITIES_W20_M_S["light"] * 2 == pytest.approx(INTENSITIES_W20_M_S["moderate"])


def test_the_field_is_seeded_in_the_mean_wind_frame_and_linear_between_samples():
    kw = dict(intensity="moderate", seed=7, duration_s=20.0, dt_s=0.05, airspeed_m_s=66.0, start_height_m=100.0,
              sink_rate_m_s=3.5, floor_height_m=4.0)
    east = Turbulence.along_approach([0.0, 5.0, 0.0], **kw)   # the mean wind blows to the east
    assert east.runs == 1 and east.samples.shape == (1, 401, 3)
    h = np.maximum(100.0 - 3.5 * np.arange(401) * 0.05, 4.0)
    g = dryden_series(np.random.default_rng(7), duration_s=20.0, dt_s=0.05, airspeed_m_s=66.0, height_m=h,
                      w20_m_s=INTENSITIES_W20_M_S["moderate"])
    np.testing.assert_allclose(east.samples[0], np.stack([-g[:, 1], g[:, 0], g[:, 2]], axis=1), atol=1e-12)
    still = Turbulence.along_approach([0.0, 0.0, 0.0], **kw)  # still air: u_g along the runway (north)
    np.testing.assert_allclose(still.samples[0], g, atol=1e-12)
    assert np.array_equal(Turbulence.along_approach([0.0, 5.0, 0.0], **kw).samples, east.samples)
    assert not np.allclose(Turbulence.along_approach([0.0, 5.0, 0.0], **{**kw, "seed": 8}).samples, east.samples)
    s0 = east.samples[0]
    np.testing.assert_allclose(east(np.array([1.025]))[0], [0, 5, 0] + 0.5 * (s0[20] + s0[21]))
    np.testing.assert_allclose(east(np.array([1e6]))[0], [0, 5, 0] + s0[-1])
    none = Turbulence.along_approach([1.0, 2.0, 0.0], **{**kw, "intensity": "none"})
    np.testing.assert_array_equal(none(np.array([3.3]))[0], [1.0, 2.0, 0.0])
    with pytest.raises(ValueError, match="turbulence intensity must be one of"):
        Turbulence.along_approach([0, 0, 0], **{**kw, "intensity": "strong"})


def _by_hand(field: Turbulence, t: float) -> np.ndarray:
    """A one-run field's wind at t, interpolated by np.interp between its samples (held after the last)."""
    s = field.samples[0]
    times = np.arange(s.shape[0]) * field.dt_s
    return field.mean_ned_m_s[0] + np.array([np.interp(t, times, s[:, c]) for c in range(3)])


def test_the_batch_is_each_runs_field_row_for_row():
    kw = dict(intensity="light", dt_s=0.05, airspeed_m_s=66.0, start_height_m=50.0, sink_rate_m_s=3.5,
              floor_height_m=4.0)
    fields = [Turbulence.along_approach([-3.0, 2.0, 0.0], seed=1, duration_s=10.0, **kw),
              Turbulence.along_approach([0.0, 0.0, 0.0], seed=2, duration_s=4.0, **kw)]  # shorter: held after
    batch = Turbulence.of(fields)
    for t in (0.0, 0.05, 1.234, 3.99, 7.5, 20.0):
        np.testing.assert_allclose(batch(np.array([t, t])), np.array([_by_hand(f, t) for f in fields]),
                                   rtol=1e-13, atol=1e-13)
        np.testing.assert_array_equal(batch(np.array([t, t])), np.concatenate([f(np.array([t])) for f in fields]))
    part = batch.take(np.array([1]))
    np.testing.assert_array_equal(part(np.array([2.2])), fields[1](np.array([2.2])))
    # take() re-indexes the shared series (repeats and takes of takes included): the same
    # winds and rates as a batch built from those runs' fields
    idx = np.array([1, 0, 1, 1])
    again = batch.take(np.array([1, 0])).take(np.array([0, 1, 0, 0]))
    built = Turbulence.of([fields[i] for i in idx])
    assert again.samples is batch.samples and again.runs == 4
    for t in (0.0, 0.7, 3.99, 9.0, 20.0):
        tt = np.full(4, t)
        np.testing.assert_array_equal(again(tt), built(tt))
        np.testing.assert_array_equal(again.rate(tt), built.rate(tt))
    lon = Turbulence.of(fields, columns=(0, 2))
    np.testing.assert_array_equal(lon(np.array([1.0, 1.0])), batch(np.array([1.0, 1.0]))[:, [0, 2]])


def test_fields_drawn_together_are_each_runs_field_alone():
    """along_approaches steps every run's recursions at once (unit_processes_batch): each run's
    samples are, bit for bit, the ones it draws alone, whatever its length, stream, intensity,
    sample interval or neighbours; and a run's own samples are not another's."""
    kw = dict(airspeed_m_s=66.0, sink_rate_m_s=3.5, floor_height_m=4.0)
    runs = [dict(mean_ned_m_s=[-3.0, 2.0, 0.0], intensity="light", seed=1, duration_s=30.0, dt_s=0.05,
                 start_height_m=120.0, **kw),
            dict(mean_ned_m_s=[0.0, 0.0, 0.0], intensity="severe", seed=2, duration_s=4.0, dt_s=0.05,
                 start_height_m=20.0, **kw),
            dict(mean_ned_m_s=[1.0, 0.0, 0.0], intensity="none", seed=3, duration_s=8.0, dt_s=0.05,
                 start_height_m=50.0, **kw),
            dict(mean_ned_m_s=[0.0, 4.0, 0.0], intensity="moderate", seed=4, duration_s=6.0, dt_s=0.02,
                 start_height_m=60.0, **kw),
            dict(mean_ned_m_s=[-3.0, 2.0, 0.0], intensity="light", seed=5, duration_s=0.05, dt_s=0.05,
                 start_height_m=120.0, **kw)]
    together = Turbulence.along_approaches(runs)
    for r, f in zip(runs, together, strict=True):
        alone = Turbulence.along_approach(**r)
        assert f.dt_s == alone.dt_s and f.samples.shape == alone.samples.shape
        np.testing.assert_array_equal(f.samples, alone.samples)
        np.testing.assert_array_equal(f.mean_ned_m_s, alone.mean_ned_m_s)
    assert not np.allclose(together[0].samples[0, :80], together[4].samples[0, :1].repeat(80, axis=0))
    first = Turbulence.along_approaches([runs[0], {**runs[0], "seed": 9}])
    assert np.array_equal(first[0].samples, together[0].samples)
    assert not np.allclose(first[1].samples, first[0].samples)
    # the batched recursion against the recursion written out for one run in Python floats
    T = np.linspace(0.2, 1.5, 41)[:, None] * np.array([1.0, 1.3, 0.7])
    xi = np.random.default_rng(11).standard_normal((41, 5))
    x = [float(xi[0, 0])]
    a = np.exp(-0.05 / T[:-1, 0])
    for k in range(40):
        x.append(float(a[k]) * x[-1] + math.sqrt(1.0 - float(a[k]) ** 2) * float(xi[k + 1, 0]))
    u = unit_processes(T, 0.05, np.random.default_rng(11))
    np.testing.assert_allclose(u[:, 0], x, rtol=1e-14, atol=1e-15)
    Phi, Q = _discretise_dryden(T[:-1, 2], 0.05)
    s = np.array([xi[0, 3] / (2.0 * T[0, 2] ** 0.5), xi[0, 4] / (2.0 * T[0, 2] ** 1.5)])
    w = [float(_second_order(T[:1, 2])[2][0] @ s)]
    for k in range(40):
        s = Phi[k] @ s + np.linalg.cholesky(Q[k]) @ xi[k + 1, 3:5]
        w.append(float(_second_order(T[k + 1:k + 2, 2])[2][0] @ s))
    np.testing.assert_allclose(u[:, 2], w, rtol=1e-10, atol=1e-12)


def test_a_batch_driven_by_a_time_varying_wind_flies_as_the_single_run_runtime():
    """A linear loop ẋ = Ax + Bu + E w(t) with a turbulent w: the batched RK4 equals the
    single-run runtime's RK4 to round-off, and the batched ROS2 (which then carries ∂ż/∂t)
    agrees with it to the check's tolerance."""
    from test_batch import _case
    from test_closed_loop import REF, LinearPlant

    from tsdesign.aircraft.base import Trim
    from tsdesign.sim import ClosedLoop, IntegrationSettings, PDCLaw, PlantRows, Wind, closed_loop, closed_loop_batch
    from tsdesign.sim.rows import matvec

    plant, ts, d, A, refs, t_final = _case(runs=2)
    E = np.array([[0.3, 0.0, 0.1], [0.0, 0.2, 0.0], [0.1, 0.0, 0.4]])
    fields = [Turbulence.along_approach([1.0, -1.0, 0.0], intensity="severe", seed=s, duration_s=6.0, dt_s=0.02,
                                        airspeed_m_s=20.0, start_height_m=30.0, sink_rate_m_s=1.0,
                                        floor_height_m=3.0) for s in (1, 2)]

    class Windy(LinearPlant):
        def derivatives(self, t, x, u, wind=None):
            return super().derivatives(t, x, u) + np.asarray(wind) @ E.T  # one state or a batch's

    class WindyBatch:
        def __init__(self, A):
            self.A = A
            one = LinearPlant(A[0], plant.B, limits=0.6)
            self.state_names, self.input_names, self.actuators = one.state_names, one.input_names, one.actuators

        def take(self, idx):
            return WindyBatch(self.A[idx])

        def derivatives(self, t, x, u, wind=None):
            return matvec(self.A, x) + matvec(plant.B, u) + matvec(E[None], wind)

    from test_batch import _Refs

    R = 2
    law = PDCLaw(d, ts, offset=(np.zeros((R, 3)), np.zeros((R, 2))))

    def batch(wind):
        return ClosedLoop(PlantRows(WindyBatch(A)), law, REF, ["x1", "x2"], np.zeros((R, 3)), np.zeros((R, 2)),
                          _Refs(refs), wind=Wind(wind))

    loop = batch(Turbulence.of(fields))
    settings = IntegrationSettings(method="rk4", rtol=1e-3)
    rk4 = closed_loop_batch(loop, t_final_s=t_final, dt=0.02, integration=settings)
    ros2 = closed_loop_batch(loop, t_final_s=t_final, dt=0.02, method="ros2",
                             integration=IntegrationSettings(method="rk4", rtol=1e-2))
    for i in range(R):
        one = closed_loop(Windy(A[i], plant.B, limits=0.6), PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2))), REF,
                          outputs=["x1", "x2"], trim=Trim(np.zeros(3), np.zeros(2), 0.0, ("x1", "x2", "x3"),
                                                          ("u1", "u2"), {}),
                          reference=refs[i], t_final=float(t_final[i]), dt=0.02, wind=Wind(fields[i]),
                          integration=settings)
        np.testing.assert_allclose(rk4[i].x, one.x, rtol=1e-9, atol=1e-11)
        assert ros2[i].integration["converged"], ros2[i].integration["checks"]
        scale = np.abs(one.x).max()
        np.testing.assert_allclose(ros2[i].x, one.x, atol=1e-2 * scale)
        # the wind mattered: without it the runs differ by more than the check's tolerance
    still = closed_loop_batch(batch(np.zeros((R, 3))), t_final_s=t_final, dt=0.02, integration=settings)
    assert np.abs(still[0].x - rk4[0].x).max() > 1e-2 * np.abs(rk4[0].x).max()


def test_the_batch_rate_is_the_slope_of_each_cell_and_zero_once_held():
    """Turbulence.rate (ROS2's time column, tsdesign.sim.steppers.ros2) against differences of
    the field itself inside each cell, with the columns the plant takes."""
    kw = dict(intensity="light", dt_s=0.05, airspeed_m_s=66.0, start_height_m=50.0, sink_rate_m_s=3.5,
              floor_height_m=4.0)
    fields = [Turbulence.along_approach([-3.0, 2.0, 0.0], seed=3, duration_s=6.0, **kw),
              Turbulence.along_approach([0.0, 0.0, 0.0], seed=4, duration_s=2.0, **kw)]
    batch = Turbulence.of(fields)
    for t in (0.0, 0.05, 0.3125, 1.9, 1.99, 4.0):  # cell starts included: the cell that begins there
        tt = np.array([t, t])
        eps = 1e-4
        slope = (batch(tt + eps) - batch(tt)) / eps
        rate = batch.rate(tt)
        held = tt / 0.05 >= np.array([f.samples.shape[1] - 1 for f in fields]) - 1e-9
        np.testing.assert_allclose(rate[~held], slope[~held], rtol=1e-7, atol=1e-9)
        np.testing.assert_array_equal(rate[held], 0.0)
    assert np.any(batch.rate(np.array([0.3, 0.3])) != 0.0)
    lon = Turbulence.of(fields, columns=(0, 2))
    np.testing.assert_array_equal(lon.rate(np.array([1.0, 1.0])), batch.rate(np.array([1.0, 1.0]))[:, [0, 2]])


def test_one_gauss_markov_series_is_the_recursion_and_the_batchs_column_bit_for_bit():
    rng = np.random.default_rng(5)
    for a in (np.full(400, math.exp(-0.05 / 2.5)), rng.uniform(0.05, 0.999, 400), np.zeros(0)):
        xi = rng.standard_normal(a.size + 1)
        x, want = float(xi[0]), [float(xi[0])]
        for k in range(a.size):  # the docstring's recursion, written out on Python floats
            x = float(a[k]) * x + math.sqrt(1.0 - float(a[k]) ** 2) * float(xi[k + 1])
            want.append(x)
        got = gauss_markov(a, xi)
        assert got.shape == (a.size + 1,)
        assert np.array_equal(got, np.array(want))
        batch = gauss_markov(np.stack([a, a[::-1]], axis=1), np.stack([xi, xi[::-1]], axis=1))
        assert np.array_equal(batch[:, 0], got)
