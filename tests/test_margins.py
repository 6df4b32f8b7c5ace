"""Margins of frozen loops (tsdesign.lmi.margins, tsdesign.lmi.engineering), against
python-control on textbook loops, against an independent interconnection of plant, actuators
and law, and against the closed loop flown with a delay just inside and outside the margin."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from noise_paths import noise_walk

from tsdesign.lmi.engineering import analyze_design, frozen_loop, noise_to_command
from tsdesign.lmi.margins import (
    all_loop_delay_margin,
    frequency_grid,
    frequency_response,
    loop_at_a_time,
    multiloop_disk_margin,
    siso_margins,
)

TEXTBOOK = [([4.0], [1, 3, 3, 1]), ([10.0, 10.0], [1, 5, 6, 0]), ([1.0], [1, 1, 0]), ([0.5, 2.0], [1, 0.8, 4, 0.5])]


@pytest.mark.parametrize("num, den", TEXTBOOK)
def test_siso_margins_are_python_controls(num, den):
    """Gain and phase margins (stability_margins), the delay margin PM/ω_c and the balanced disk
    margin (disk_margins) of textbook loops."""
    L = control.tf(num, den)
    s = control.ss(L)
    w = frequency_grid(s.A)
    def response(x):
        return frequency_response(s.A, s.B, s.C, s.D, x)[:, 0, 0]

    m = siso_margins(response(w), w, response)
    rough = siso_margins(response(w), w)  # crossings interpolated on the grid alone
    gm, pm, _, _, wgc, _ = control.stability_margins(L)
    assert rough.phase_margin_deg == pytest.approx(pm, abs=0.05)
    dm, dgm_db, dpm = control.disk_margins(L, w)
    assert m.gain_margin_db == (pytest.approx(20 * math.log10(gm), abs=1e-3) if np.isfinite(gm) else math.inf)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-3)
    assert m.delay_margin_s == pytest.approx(math.radians(pm) / wgc, rel=1e-4)
    assert m.disk_margin_db == pytest.approx(dgm_db, rel=1e-6) and m.disk_margin_deg == pytest.approx(dpm, rel=1e-6)


def test_a_downward_gain_margin_is_found_where_the_loop_is_above_one_at_180_deg():
    """L = 2 (s + 1) / (s (s − 1)): open-loop unstable, closed loop s² + s + 2; its phase crosses
    −180° where |L| = 2, so the loop keeps its stability down to half its gain: 6.02 dB downward
    (python-control's gm = 0.5)."""
    L = control.tf([2.0, 2.0], [1.0, -1.0, 0.0])
    s = control.ss(L)
    w = frequency_grid(s.A)
    m = siso_margins(frequency_response(s.A, s.B, s.C, s.D, w)[:, 0, 0], w)
    gm, pm, *_ = control.stability_margins(L)
    assert gm == pytest.approx(0.5) and m.gain_margin_db == pytest.approx(20 * math.log10(1 / gm), abs=1e-3)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-3)


def test_loop_at_a_time_of_a_diagonal_loop_is_each_channel_and_the_multiloop_disk_is_the_worst():
    l1, l2 = control.ss(control.tf([4.0], [1, 3, 3, 1])), control.ss(control.tf([10.0, 10.0], [1, 5, 6, 0]))
    L = control.append(l1, l2)
    w = frequency_grid(L.A)
    Lw = frequency_response(L.A, L.B, L.C, L.D, w)
    lat = loop_at_a_time(Lw)
    np.testing.assert_allclose(lat[:, 0], frequency_response(l1.A, l1.B, l1.C, l1.D, w)[:, 0, 0], rtol=1e-6, atol=1e-12)
    alpha, dgm, dpm = multiloop_disk_margin(Lw)
    each = [control.disk_margins(x, w)[0] for x in (l1, l2)]
    assert alpha == pytest.approx(min(each), rel=1e-6)


def test_the_all_loop_delay_margin_is_where_the_delayed_loop_goes_unstable():
    """A coupled 2 × 2 loop: the same delay in both channels, as an 8th-order Padé, leaves the loop
    stable at 0.97 τ and unstable at 1.03 τ."""
    P = control.ss([[-1.0, 2.0], [-0.5, -2.0]], [[1.0, 0.3], [0.2, 1.0]], [[3.0, 0.5], [0.4, 2.0]], np.zeros((2, 2)))
    w = frequency_grid(P.A)
    tau, wc = all_loop_delay_margin(frequency_response(P.A, P.B, P.C, P.D, w), w)
    assert np.isfinite(tau) and wc > 0

    def stable(t):
        num, den = control.pade(t, 8)
        d = control.ss(control.tf(num, den))
        D = control.append(d, d)
        cl = control.feedback(P * D, np.eye(2))
        return np.max(np.linalg.eigvals(cl.A).real) < 0

    assert stable(0.97 * tau) and not stable(1.03 * tau)


def _design():
    from test_closed_loop import _plant_and_design

    return _plant_and_design()


def test_the_frozen_loop_breaks_are_the_interconnection_of_plant_actuators_and_law():
    """Built independently with python-control: plant P(s) = (sI − A)⁻¹B, actuator lags
    1/(τs + 1), the law C(s) from x to u (K₁ + K₃ ∫ with ė_i = C x − C_m x_m, the reference model
    unexcited): L_u = −C P Act and L_y = −P Act C; and closing either break gives the same loop."""
    plant, ts, aug, d = _design()
    tau = np.array([0.05, 0.2])
    beta = np.ones(aug.r) / aug.r
    fl = frozen_loop(d, aug, beta, tau)
    n, nm, ny, m = aug.n, aug.n_m, aug.n_y, aug.m
    K = d.gains(beta)[0]
    K1, K2, K3 = K[:, :n], K[:, n:n + nm], K[:, n + nm:]
    Ax, Bx = aug.A[0][:n, :n], aug.Bu[0][:n]
    P = control.ss(Ax, Bx, np.eye(n), np.zeros((n, m)))
    act = control.append(*[control.ss(control.tf([1.0], [t, 1.0])) for t in tau])
    Am, Cm = aug.A[0][n:n + nm, n:n + nm], -aug.A[0][n + nm:, n:n + nm]
    Cy = aug.A[0][n + nm:, :n]
    ctrl = control.ss(np.block([[Am, np.zeros((nm, ny))], [-Cm, np.zeros((ny, ny))]]),
                      np.vstack([np.zeros((nm, n)), Cy]), np.hstack([K2, K3]), K1)
    w = np.logspace(-2, 2, 60)
    Lu = -(ctrl * P * act)
    Ly = -(P * act * ctrl)
    np.testing.assert_allclose(frequency_response(*fl.actuators, w), np.moveaxis(Lu(1j * w), -1, 0), rtol=1e-8,
                               atol=1e-10)
    np.testing.assert_allclose(frequency_response(*fl.sensors, w), np.moveaxis(Ly(1j * w), -1, 0), rtol=1e-8,
                               atol=1e-10)
    As, Bs, Cs, _ = fl.sensors
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(As - Bs @ Cs)),
                               np.sort_complex(np.linalg.eigvals(fl.closed_A)), rtol=1e-8, atol=1e-9)


def test_analyze_design_names_every_break_and_point_and_its_worst(tmp_path):
    plant, ts, aug, d = _design()
    points = {"vertex 1": np.eye(aug.r)[0]}
    eng = analyze_design(d, aug, points, lags_s=np.array([0.05, 0.05]))
    breaks = {r["break"] for r in eng["loops"]}
    assert breaks == {"actuator:u1", "actuator:u2", "all actuators", "sensor:x1", "sensor:x2", "sensor:x3",
                      "all sensors"}
    for r in eng["loops"]:
        assert set(r) >= {"gain_margin_db", "phase_margin_deg", "disk_margin_db", "disk_margin_deg", "delay_margin_s",
                          "break", "point"}
        assert r["gain_margin_db"] >= 0 and r["disk_margin_db"] >= 0
    every = eng["worst"]["all actuators"]
    single = min(eng["worst"][f"actuator:{u}"]["disk_margin_db"] for u in ("u1", "u2"))
    assert every["disk_margin_db"] <= single + 1e-9  # all loops at once can only be smaller
    rows = noise_to_command(d, aug, points, {"x1": (0.1, "test")})
    K = d.gains(points["vertex 1"])[0]
    assert [r["command_SI"] for r in rows] == pytest.approx(list(np.abs(K[:, 0]) * 0.1))


class _Linear:
    """ẋ = A x + B u as a NonlinearModel with lagged actuators (tsdesign.sim's plant contract)."""

    def __new__(cls, A, B, tau):
        from tsdesign.aircraft.actuators import ActuatorSet, ActuatorSpec
        from tsdesign.aircraft.base import NonlinearModel, Trim
        from tsdesign.layout import Layout

        class Plant(NonlinearModel):
            state_layout = Layout(tuple(f"x{i + 1}" for i in range(A.shape[0])), ("-",) * A.shape[0])
            input_layout = Layout(tuple(f"u{j + 1}" for j in range(B.shape[1])), ("-",) * B.shape[1])
            actuators = ActuatorSet(tuple(ActuatorSpec(f"u{j + 1}", tau, -1e9, 1e9, 1e9, False)
                                          for j in range(B.shape[1])))

            def derivatives(self, t, x, u, wind=None):
                return x @ A.T + u @ B.T

            def trim(self):
                return Trim(np.zeros(A.shape[0]), np.zeros(B.shape[1]), 0.0, self.state_names, self.input_names, {})

        return Plant()


@pytest.mark.parametrize("factor, grows", [(0.85, False), (1.15, True)])
def test_a_delay_margin_is_confirmed_by_flying_just_inside_and_outside_it(factor, grows):
    """The all-actuator delay margin of a design's frozen loop (with the plant's 0.05 s lags),
    flown on the plant with every command delayed (DelayedInputs, Padé order 6): the
    oscillation excited by a step dies out at 0.85 τ and grows at 1.15 τ."""
    from test_closed_loop import REF, _plant_and_design

    from tsdesign.sim import PDCLaw, closed_loop
    from tsdesign.sim.command_path import DelayedInputs
    from tsdesign.sim.references import Command, RampSequence

    lin, ts, aug, d = _plant_and_design()
    tau = analyze_design(d, aug, {"lti": np.ones(1)}, lags_s=np.full(2, 0.05))["worst"]["all actuators"]
    tau = tau["delay_margin_s"]
    assert 0.01 < tau < 5.0
    plant = DelayedInputs(_Linear(lin.A, lin.B, 0.05), factor * tau)
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.5, 0, 0.1)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=plant.trim(), reference=ref, t_final=40 * tau + 20,
                      dt=tau / 20, anti_windup=False)
    e = np.abs(res.y[:, 0] - res.y_m[:, 0])
    half = e.size // 2
    late, early = e[-half // 2:].max(), e[half // 2:half].max()
    assert (late > 2 * early) == grows, (late, early, res.status)


def test_a_gain_on_one_command_scales_that_row_of_the_law():
    from test_closed_loop import _plant_and_design

    from tsdesign.sim import PDCLaw
    from tsdesign.sim.command_path import GainedLaw

    _, ts, _, d = _plant_and_design()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    g = GainedLaw(law, ("u1", "u2"), {"u2": 1.8})
    x = np.array([[0.1, -0.2, 0.3]])
    a, b = law.schedule(x, np.zeros((1, 2))), g.schedule(x, np.zeros((1, 2)))
    np.testing.assert_array_equal(b.K[:, 0], a.K[:, 0])
    np.testing.assert_allclose(b.K[:, 1], 1.8 * a.K[:, 1]) and np.testing.assert_allclose(b.N[:, 1], 1.8 * a.N[:, 1])
    with pytest.raises(ValueError, match="plant's inputs are"):
        GainedLaw(law, ("u1", "u2"), {"elevator": 2.0})


@pytest.mark.slow
def test_tsdesign_analyze_reports_a_delay_margin_the_f16_flies_inside_and_departs_outside(tmp_path, capsys):
    """The shipped F-16 design: `tsdesign analyze` names every break; flown on the nonlinear F-16
    from the initial trim with every command delayed (`simulate --input-delay-s`), the loop flies
    (converged) at 0.85 × the all-actuator delay margin of the initial trim's frozen loop and
    departs (converged, exit 3) at 1.15 ×."""
    import json

    from tsdesign.cli import main

    design = tmp_path / "f16"
    assert main(["design", "synthesis/f16_mrc_hinf.toml", "--out", str(design), "--time-scale", "0.02",
                 "--workers", "1"]) == 0
    assert main(["analyze", "synthesis/f16_mrc_hinf.toml", str(design), "--out", str(tmp_path / "an")]) == 0
    res = json.loads((tmp_path / "an" / "results.json").read_text())
    assert "all actuators: disk margin" in capsys.readouterr().out
    assert (tmp_path / "an" / "report.html").read_text().count("<h2>Engineering verdict</h2>") == 1
    row = next(r for r in res["engineering"]["loops"] if r["point"] == "initial trim" and r["break"] == "all actuators")
    tau = row["delay_margin_s"]
    assert 0.01 < tau < 0.2
    verdicts = {}
    for f in (0.85, 1.15):
        out = tmp_path / f"delay_{f}.json"
        code = main(["simulate", "synthesis/f16_mrc_hinf.toml", str(design), "--input-delay-s", str(f * tau),
                     "--time-scale", "0.15", "--out", str(out)])
        runs = json.loads(out.read_text())
        verdicts[f] = (code, {m["status"] for laws in runs.values() for m in laws.values()},
                       all(m["integration"]["converged"] for laws in runs.values() for m in laws.values()))
    assert verdicts[0.85] == (0, {"flown"}, True), verdicts
    assert verdicts[1.15][0] == 3 and verdicts[1.15][1] == {"left the envelope"} and verdicts[1.15][2], verdicts


def test_the_verdict_states_the_sensor_set_and_the_noise_basis_of_the_aircraft():
    """The F-16's model declares V, alpha, q, theta, h measured: its law reads only measured states,
    and its altitude noise is the air-data altitude's (not the A310's glide deviation); a state no
    sensor gives (an actuator position) is named as read unmeasured."""
    from tsdesign.lmi import ReferenceModel, model_reference, synthesize
    from tsdesign.polytope.ts_model import TSModel
    from tsdesign.recipe import load_recipe
    from tsdesign.stages import build_polytope, sensor_set

    rec = load_recipe("f16_mrc_hinf")
    step = build_polytope(rec, progress=False)
    plant = step.plant
    assert sensor_set(step.ts_model, plant) == {"measured": ["V", "alpha", "q", "theta", "h"], "read_unmeasured": [],
                                                "declared_by": "the aircraft model's [sensors]"}
    ts = TSModel.from_lti(-np.eye(2), np.ones((2, 1)), state_names=("q", "de_position"), input_names=("de",))
    a310 = load_recipe("a310_autoland").plant.build()
    assert sensor_set(ts, a310)["read_unmeasured"] == ["de_position"]
    aug = model_reference(step.ts_model, ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2)),
                          outputs=["V", "h"])
    d = synthesize(aug, condition="quadratic", solver="TSDESIGN-IPM")
    rows = noise_to_command(d, aug, {"v1": np.eye(aug.r)[0]}, plant.sensor_errors)
    h = [r for r in rows if r["sensor"] == "h"]
    assert h and all("barometric" in r["basis"] and r["error_SI"] == 1.0 for r in h)
    assert {r["sensor"] for r in rows} == {"V", "alpha", "q", "theta", "h"}


def test_the_noise_rms_of_the_verdict_is_a_monte_carlo_of_the_closed_loop():
    """First-order noise (σ, τ) on one sensed state of a frozen loop with an actuator lag: the
    verdict's RMS command (a Lyapunov equation) against 4000 runs of the loop sampled exactly
    (Van Loan's discretisation of the noise), after the transient; and the sensor break closed is the
    frozen closed loop."""
    from test_closed_loop import _plant_and_design

    from tsdesign.lmi.engineering import frozen_loop, noise_rms

    plant, ts, aug, d = _plant_and_design()
    fl = frozen_loop(d, aug, np.ones(1), lags_s=np.array([0.1, 0.0]), point="trim")
    As, Bs, mCs, _ = fl.sensors
    A_cl = As + Bs @ (-mCs)
    np.testing.assert_allclose(A_cl, fl.closed_A, atol=1e-12)
    sigma, tau = 0.2, 0.5
    rows = noise_rms([fl], {"x1": (sigma, "test")}, {"x1": tau})
    assert {r["input"] for r in rows} == {"u1", "u2"} and all(r["sensor"] == "x1" for r in rows)
    # the loop with the noise state, sampled every h exactly, 4000 runs from rest
    Cu, Du = fl.sensor_command
    Cs = -mCs
    nq = A_cl.shape[0]
    x = noise_walk(A_cl, Bs[:, 0], sigma, tau, 0.05, np.zeros((4000, nq + 1)), int(60.0 / 0.05),
                   np.random.default_rng(3))
    u = x @ np.hstack([Cu + Du @ Cs, Du[:, :1]]).T
    mc = u.std(axis=0)
    for r in rows:
        k = ["u1", "u2"].index(r["input"])
        assert r["rms_SI"] == pytest.approx(mc[k], rel=0.05)


def test_an_error_on_the_reference_commands_what_a_monte_carlo_of_the_loop_says():
    """reference_noise (the glide deviation through the reference): first-order noise (σ, τ) on the
    reference of one tracked output, the RMS command against 4000 exactly sampled runs of the frozen
    closed loop from r (u = K ξ + N r), and the steady command of the error held at σ against the
    loop's response integrated to rest (matrix exponential)."""
    from scipy.linalg import expm
    from test_closed_loop import _plant_and_design

    from tsdesign.errors import InvalidInput
    from tsdesign.lmi.analysis import frozen_closed_loop
    from tsdesign.lmi.engineering import reference_noise

    plant, ts, aug, d = _plant_and_design()
    sigma, tau = 0.3, 0.5
    rms, held = reference_noise(d, aug, {"trim": np.ones(1)}, "x2", sigma, tau, "test")
    assert {r["input"] for r in rms} == {"u1", "u2"} and all(r["path"] == "reference" for r in rms + held)
    A, B, _, _ = frozen_closed_loop(d, aug, np.ones(1))
    K, N = d.gains(np.ones(1))
    j = 1  # r = (r_x1, r_x2): the second reference
    x = noise_walk(A, B[:, j], sigma, tau, 0.05, np.zeros((4000, A.shape[0] + 1)), int(60.0 / 0.05),
                   np.random.default_rng(5))
    u = x @ np.hstack([K, N[:, j:j + 1]]).T
    mc = u.std(axis=0)
    xi = expm(np.block([[A, B[:, j:j + 1]], [np.zeros((1, A.shape[0] + 1))]]) * 200.0)[:-1, -1] * sigma
    steady = K @ xi + N[:, j] * sigma
    for r in rms:
        k = ["u1", "u2"].index(r["input"])
        assert r["rms_SI"] == pytest.approx(mc[k], rel=0.05)
    for r in held:
        k = ["u1", "u2"].index(r["input"])
        assert r["command_SI"] == pytest.approx(abs(steady[k]), rel=1e-6)
    with pytest.raises(InvalidInput, match="is not a tracked output"):
        reference_noise(d, aug, {"trim": np.ones(1)}, "x3", sigma, tau, "test")
