"""Shaped command weights with states of their own (tsdesign.lmi.frequency_weights,
docs/frequency_weights.md): γ against the weighted frozen loop built by hand (python-control),
the law's high-frequency command against the unweighted design's, and the refusals."""

from __future__ import annotations

import numpy as np
import pytest

from tsdesign.errors import InvalidInput
from tsdesign.lmi import PoleRegion, ReferenceModel, model_reference, synthesize
from tsdesign.lmi.analysis import frozen_closed_loop, hinf_norm
from tsdesign.lmi.frequency_weights import CommandWeight, weighted_system
from tsdesign.polytope.ts_model import GridWeights, TSModel

REF = ReferenceModel([[-0.5]], [[0.5]], [[1.0]])
W = CommandWeight("u", gain=1.0, corner_rad_s=5.0)


def _aug():
    rng = np.random.default_rng(4)
    A0, B0 = rng.standard_normal((2, 2)), rng.standard_normal((2, 1))
    A = np.stack([A0 + 0.1 * rng.standard_normal((2, 2)) for _ in range(2)])
    B = np.stack([B0 + 0.1 * rng.standard_normal((2, 1)) for _ in range(2)])
    ts = TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2"), ("u",),
                 premise_states=("x1",))
    return model_reference(ts, REF, outputs=["x1"])


def _weighted_loop(d, aug, beta, w: CommandWeight):
    """The frozen loop with the filter ẋ_w = −ω x_w + u, z_w = k(u − ω x_w), written out."""
    A, B, C, D = frozen_closed_loop(d, aug, beta)
    K, N = d.gains(beta)
    Ku, Nu = K[0:1], (N @ aug.Er)[0:1]  # the one input's command u = K ξ + N r
    k, om = w.gain, w.corner_rad_s
    Aw = np.block([[A, np.zeros((A.shape[0], 1))], [Ku, -om * np.eye(1)]])
    Bw = np.vstack([B, Nu])
    Cw = np.block([[C, np.zeros((C.shape[0], 1))], [k * Ku, -k * om * np.eye(1)]])
    Dw = np.vstack([D, k * Nu])
    return Aw, Bw, Cw, Dw


def test_gamma_bounds_the_weighted_frozen_loops_and_the_law_reads_no_filter_state():
    aug = _aug()
    d = synthesize(aug, condition="quadratic", command_weights=[W])
    assert [K.shape for K in d.K] == [(1, aug.n_a)] * aug.r  # the plain PDC law on ξ
    assert d.constraints["command_weights"]["weights"][0]["transfer"] == "1 s / (s + 5)"
    for b in np.linspace(0.0, 1.0, 6):
        beta = np.array([b, 1.0 - b])
        A, B, C, D = _weighted_loop(d, aug, beta, W)
        assert np.max(np.linalg.eigvals(A).real) < 0
        assert hinf_norm(A, B, C, D, tol=1e-9) <= d.gamma * (1 + 1e-4)


def test_the_weighted_system_is_the_filter_written_out():
    """eq. W-2 frozen with the law's gains (zero on the filter's state) is the loop of the filter
    ẋ_w = −ω x_w + u, z_w = k(u − ω x_w) appended by hand, matrix for matrix."""
    aug = _aug()
    d = synthesize(aug, condition="quadratic")
    ae = weighted_system(aug, [W])
    assert ae.n_a == aug.n_a + 1 and ae.n_z == aug.n_z + 1
    for beta in (np.array([1.0, 0.0]), np.array([0.3, 0.7])):
        K, N = d.gains(beta)
        Ke = np.hstack([K, np.zeros((1, 1))])
        A = np.tensordot(beta, ae.A, 1) + np.tensordot(beta, ae.Bu, 1) @ Ke
        B = np.tensordot(beta, ae.Bw0, 1) + np.tensordot(beta, ae.Bu, 1) @ N @ ae.Er
        C, D = ae.Cz + ae.Dzu @ Ke, ae.Dzu @ N @ ae.Er
        for got, want in zip((A, B, C, D), _weighted_loop(d, aug, beta, W), strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_the_weight_cuts_the_high_frequency_command():
    """Above the corner the weighted law's command response to the reference is smaller than the
    unweighted law's (the transfer r -> u of the frozen loop at a vertex), and γ is larger."""
    aug = _aug()
    plain = synthesize(aug, condition="quadratic")
    strong = CommandWeight("u", gain=20.0, corner_rad_s=5.0)
    shaped = synthesize(aug, condition="quadratic", command_weights=[strong])
    beta = np.array([1.0, 0.0])

    def command_gain(d, omega):
        A, B, _, _ = frozen_closed_loop(d, aug, beta)
        K, N = d.gains(beta)
        G = K @ np.linalg.solve(1j * omega * np.eye(A.shape[0]) - A, B[:, :1]) + (N @ aug.Er)[:, :1]
        return float(abs(G[0, 0]))

    assert shaped.gamma > plain.gamma
    for omega in (50.0, 200.0):
        assert command_gain(shaped, omega) < 0.5 * command_gain(plain, omega)


def test_a_pole_region_holds_for_the_laws_poles_with_a_weight():
    """With a disk |λ| <= 3 rad/s and a weight whose corner (5 rad/s) lies outside it: the law's
    frozen closed-loop poles (the reference model's apart) are in the disk; the filter's pole -5 is
    not the law's to move and is not constrained."""
    aug = _aug()
    d = synthesize(aug, condition="quadratic", command_weights=[W], pole_region=PoleRegion(max_radius=3.0))
    free = synthesize(aug, condition="quadratic", command_weights=[W])
    ref_poles = np.linalg.eigvals(REF.A_m)
    worst, worst_free = 0.0, 0.0
    for b in np.linspace(0.0, 1.0, 5):
        beta = np.array([b, 1.0 - b])
        for des, acc in ((d, "d"), (free, "f")):
            ev = list(np.linalg.eigvals(frozen_closed_loop(des, aug, beta)[0]))
            for p in ref_poles:  # drop the reference model's own poles
                ev.pop(int(np.argmin(np.abs(np.array(ev) - p))))
            m = max(abs(e) for e in ev)
            if acc == "d":
                worst = max(worst, m)
            else:
                worst_free = max(worst_free, m)
    assert worst <= 3.0 * (1 + 1e-6) < worst_free
    assert d.constraints["pole_region"] and d.constraints["command_weights"]


def test_command_weights_refuse_what_they_are_not_written_for():
    aug = _aug()
    with pytest.raises(InvalidInput, match="not an input"):
        synthesize(aug, condition="quadratic", command_weights=[CommandWeight("de", 1.0, 5.0)])
    with pytest.raises(InvalidInput, match="weighted twice"):
        synthesize(aug, condition="quadratic", command_weights=[W, W])
    with pytest.raises(InvalidInput, match="cannot be combined with gain_bound"):
        synthesize(aug, condition="quadratic", command_weights=[W], gain_bound=10.0)
    with pytest.raises(InvalidInput, match="continuous conditions"):
        synthesize(aug, condition="T1-Q", mu=0.3, command_weights=[W])
    with pytest.raises(InvalidInput, match="corner_rad_s must be a number > 0"):
        CommandWeight("u", 1.0, 0.0)
