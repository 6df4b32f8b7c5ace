"""The frozen closed loop's ramp lag (tsdesign.lmi.analysis.ramp_lag) and the guidance
lead built on it (the autoland's ``[landing] lead = "closed-loop"``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lsim

from tsdesign.lmi import ReferenceModel, model_reference, synthesize
from tsdesign.lmi.analysis import frozen_closed_loop, ramp_lag
from tsdesign.polytope import TSModel


def _design(rng, effort: float = 0.3):
    A = rng.standard_normal((3, 3)) - 1.5 * np.eye(3)
    B = rng.standard_normal((3, 2))
    ts = TSModel.from_lti(A, B)
    ref = ReferenceModel(np.diag([-0.5, -0.25]), np.diag([0.5, 0.25]), np.eye(2))
    aug = model_reference(ts, ref, outputs=list(ts.state_names[:2]), effort_weight=effort)
    return aug, synthesize(aug, condition="lti")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_ramp_lag_is_the_simulated_closed_loops_steady_error_on_ramps(seed):
    """Simulated (scipy lsim of the frozen closed loop) on a ramp in each reference in turn,
    y(t) − r(t) settles at −L ṙ; led by L ṙ, the reference puts y on the ramp."""
    aug, d = _design(np.random.default_rng(seed))
    beta = np.ones(1)
    L = ramp_lag(d, aug, beta)
    A, B, _, _ = frozen_closed_loop(d, aug, beta)
    Br = B[:, :aug.n_r]
    Cy = np.zeros((aug.n_y, aug.n_a))
    Cy[:, :aug.n] = aug.C
    slowest = 1.0 / np.min(-np.linalg.eigvals(A).real)
    t = np.linspace(0.0, 40.0 * slowest, 4001)
    for k, rate in ((0, 0.7), (1, -1.3)):
        r = np.zeros((t.size, aug.n_r))
        r[:, k] = rate * t
        _, y, _ = lsim((A, Br, Cy, np.zeros((aug.n_y, aug.n_r))), r, t)
        np.testing.assert_allclose(y[-1] - r[-1], -L[:, k] * rate, rtol=1e-6, atol=1e-9)
        led = r.copy()
        led[:, :] += L[:, k] * rate
        _, y, _ = lsim((A, Br, Cy, np.zeros((aug.n_y, aug.n_r))), led, t)
        np.testing.assert_allclose(y[-1], r[-1], atol=1e-6 * abs(rate) * t[-1])


def test_the_ramp_lag_of_a_perfect_tracker_is_the_reference_models_time_constant():
    """With the plant's state following y_m exactly (a loop much faster than the reference model),
    L tends to the reference model's time constants, diag(2, 4) s here."""
    # a 1-state-per-output plant, ẋ = u, under u = 50 (y_m − x) + ẏ_m: x follows y_m (ė_i = x − y_m)
    ts = TSModel.from_lti(np.zeros((2, 2)), np.eye(2))
    ref = ReferenceModel(np.diag([-0.5, -0.25]), np.diag([0.5, 0.25]), np.eye(2))
    aug = model_reference(ts, ref, outputs=list(ts.state_names), effort_weight=0.3)

    class Exact:
        def gains(self, beta):  # u = K (x, x_m, e_i) + N r with u = 50 (x_m − x) + A_m x_m + B_m r
            K = np.hstack([-50.0 * np.eye(2), 50.0 * np.eye(2) + ref.A_m, -0.01 * np.eye(2)])
            return K, ref.B_m

    L = ramp_lag(Exact(), aug, np.ones(1))
    np.testing.assert_allclose(L, np.diag([2.0, 4.0]), rtol=1e-3, atol=1e-3)


def test_an_unstable_frozen_loop_is_refused():
    ts = TSModel.from_lti(np.eye(1), np.eye(1))
    ref = ReferenceModel(-np.eye(1), np.eye(1), np.eye(1))
    aug = model_reference(ts, ref, outputs=list(ts.state_names), effort_weight=0.3)

    class Open:
        def gains(self, beta):
            return np.zeros((1, 3)), np.zeros((1, 1))

    with pytest.raises(ValueError, match="not stable"):
        ramp_lag(Open(), aug, np.ones(1))
    from tsdesign.errors import TsdesignError

    with pytest.raises(TsdesignError):  # a landing run records it as not flown (fly_landing catches these)
        ramp_lag(Open(), aug, np.ones(1))


def test_the_speed_lead_offsets_the_speed_reference_by_the_commanded_rate():
    """r_u = u_app + L_uh·ḣ_c: on the glide path ḣ_c = −V_g tan|γ| (faded like the height's lead),
    in the flare the flare's rate; with L_uh = 0 the speed reference is u_app."""
    from tsdesign.landing import GlidePath

    kw = dict(u_approach_m_s=66.0, glide_slope_rad=math.radians(-3.0), aim_point_m=300.0,
              touchdown_cg_height_m=5.8, lead_s=9.4, flare_height_m=24.0, touchdown_sink_m_s=0.6)
    g = GlidePath(speed_lead_s=-0.8, **kw)
    x_on = 300.0 - 100.0 / math.tan(math.radians(3.0))
    state = np.array([66.0, 0.0, 0.0, 0.0, 105.8, x_on])
    rate = -66.0 * math.tan(math.radians(3.0))
    assert g(0.0, state)[0] == pytest.approx(66.0 - 0.8 * rate)
    assert g(0.0, state)[1] == pytest.approx(105.8 + 9.4 * rate)
    assert GlidePath(**kw)(0.0, state)[0] == 66.0
    faded = GlidePath(speed_lead_s=-0.8, fade_s=5.0, **kw)
    assert faded(5.0, state)[0] == pytest.approx(66.0 - 0.8 * (1 - math.exp(-1.0)) * rate)
    low = np.array([66.0, 0.0, 0.0, 0.0, 5.8 + 10.0, 250.0])  # 10 m above touchdown: in the flare
    tau = g.flare_time_constant(66.0)
    flare_rate = -(10.0 + tau * 0.6) / tau
    assert g(0.0, low)[0] == pytest.approx(66.0 - 0.8 * flare_rate)
    assert g(0.0, low)[1] == pytest.approx(15.8 + 9.4 * flare_rate)


@pytest.mark.slow
def test_the_closed_loop_lead_puts_the_6dof_aircraft_on_the_glide_path():
    """The 6-DOF recipe's law on the nominal approach (still air, single-run runtime): led by
    the reference model's τ_m alone it flies above the glide path and slow, by the steady errors
    the frozen closed loop's ramp lag predicts — (L_hh − τ_m)·|ḣ| high and L_uh·ḣ slow; led by
    L ("closed-loop") it flies on the path at the approach speed."""
    import dataclasses
    from pathlib import Path

    from tsdesign.autoland import design_autoland
    from tsdesign.landing.benchmark import nominal
    from tsdesign.landing.flight import _approach, fly_landing

    bundle, _ = design_autoland(Path(__file__).resolve().parents[1] / "synthesis" / "a310_autoland.toml",
                                progress=False)
    runs = {}
    for lead in ("reference-model", "closed-loop"):
        b = dataclasses.replace(bundle, settings=dataclasses.replace(bundle.settings, turbulence="none", lead=lead))
        ap = _approach(b, nominal())
        res = fly_landing(b, nominal(), keep_trajectory=True)["trajectory"]
        names = list(res.state_names)
        h, x, u = (res.x[:, names.index(k)] for k in ("h", "x", "u"))
        steady = (res.t > 40.0) & (h - ap.guide.touchdown_cg_height_m > 60.0)  # settled, above the flare
        assert steady.sum() > 100
        high = h[steady] - np.array([ap.guide.path_height(v) for v in x[steady]])
        runs[lead] = (ap.guide, np.median(high), np.median(u[steady]) - ap.guide.u_approach_m_s)
    tau_m = runs["reference-model"][0].lead_s
    led, high_led, slow_led = runs["closed-loop"]
    rate = -66.0 * math.tan(math.radians(3.0))  # about the approach's vertical rate
    assert high_led == pytest.approx(0.0, abs=1.0) and slow_led == pytest.approx(0.0, abs=0.3)
    _, high, slow = runs["reference-model"]
    assert high == pytest.approx((led.lead_s - tau_m) * -rate, rel=0.1)
    assert slow == pytest.approx(led.speed_lead_s * -rate, rel=0.1)
    assert high > 10.0
