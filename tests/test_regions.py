"""Pole-region LMIs: exact on loops whose poles are known (a fixed gain,
analysis problems at a region boundary just inside and just outside),
end to end through synthesize (eigenvalues of every frozen loop), the
reference model's poles left alone, and mutations."""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest
from test_lmi import random_lti_aug, random_ts_aug

from tsdesign.lmi import PoleRegion, synthesize
from tsdesign.lmi.conditions import T1Q, Quadratic
from tsdesign.lmi.regions import movable_A


def _movable_poles(aug, K, i=0):
    """Eigenvalues of the closed loop without the reference model's own (A_m) poles."""
    A = aug.A[i] + aug.Bu[i] @ K
    keep = [k for k in range(aug.n_a) if not aug.n <= k < aug.n + aug.n_m]
    return np.linalg.eigvals(A[np.ix_(keep, keep)])  # block-triangular: x_m does not feed back


def _stabilising_gain(aug):
    return synthesize(aug, condition="lti").K[0]


def _feasible(cond, aug, K, mu=0.05):
    """Is the region LMI set of ``cond`` strictly feasible for the fixed gain K?
    (The bounded phase-1 problem: the largest common margin t, variables in a box.)"""
    t = cp.Variable()
    na = aug.n_a
    if isinstance(cond, T1Q):
        R = cp.Variable((na, na))
        V = {"R": R, "S": [K @ R], "P_decay": cp.Variable((na, na), symmetric=True),
             "X_radius": cp.Variable((na, na), symmetric=True),
             "P_sector": cp.Variable((2 * na, 2 * na), symmetric=True)}
        cons = [mu * (R + R.T) << -t * np.eye(na)]
        box = [R, V["P_decay"], V["X_radius"], V["P_sector"]]
    else:
        X = cp.Variable((na, na), symmetric=True)
        V = {"Xs": [X], "Fs": [K @ X]}
        cons = [X >> t * np.eye(na)]
        box = [X]
    for lmi in cond.region_lmis(aug, V, mu, "cvxpy"):
        I = np.eye(lmi.matrix.shape[0])
        cons.append(lmi.matrix << -t * I if lmi.sense == "<" else lmi.matrix >> t * I)
    cons += [cp.abs(v) <= 1e3 for v in box] + [t <= 1.0]
    prob = cp.Problem(cp.Maximize(t), cons)
    prob.solve(solver="CLARABEL")
    assert prob.status in ("optimal", "optimal_inaccurate"), prob.status
    return float(t.value) > 1e-7


@pytest.mark.parametrize("family", [Quadratic, T1Q], ids=["dual", "theorem1"])
@pytest.mark.parametrize("kind", ["decay", "radius", "sector"])
def test_region_lmis_are_exact_at_the_poles_of_a_fixed_loop(family, kind):
    aug = random_lti_aug(4)
    K = _stabilising_gain(aug)
    lam = _movable_poles(aug, K)
    if kind == "decay":
        true = float(np.min(-lam.real))
        make = lambda f: PoleRegion(min_decay=f * true)  # noqa: E731
    elif kind == "radius":
        true = float(np.max(np.abs(lam)))
        make = lambda f: PoleRegion(max_radius=f * true)  # noqa: E731
    else:
        ang = np.degrees(np.arctan2(np.abs(lam.imag), -lam.real))
        true = float(np.max(ang))
        if true < 5.0:
            pytest.skip("this loop has (almost) real poles")
        make = lambda f: PoleRegion(max_angle_deg=min(f * true, 89.0))  # noqa: E731
    inside, outside = make(1.1 if kind != "decay" else 0.9), make(0.9 if kind != "decay" else 1.1)
    assert np.all(inside.contains(lam)) and not np.all(outside.contains(lam))
    assert _feasible(family().with_region(inside), aug, K)
    assert not _feasible(family().with_region(outside), aug, K)


@pytest.mark.parametrize("condition", ["T1-Q", "quadratic"])
def test_constrained_designs_put_every_frozen_loop_in_the_region_at_a_cost_in_gamma(condition):
    aug = random_ts_aug(1)
    free = synthesize(aug, condition=condition, mu=0.1)
    lam_free = np.concatenate([_movable_poles(aug, free.gains(b)[0], i) for i, b in enumerate(np.eye(2))])
    # a region the free design violates: faster decay than its slowest mode, a radius below its fastest
    region = PoleRegion(min_decay=1.5 * float(np.min(-lam_free.real)), max_radius=50.0)
    d = synthesize(aug, condition=condition, mu=0.1, pole_region=region)
    assert d.ok and d.constraints["pole_region"]["min_decay_rad_s"] == region.min_decay
    for b1, lam in _frozen_movable_poles(aug, d):
        assert np.all(region.contains(lam, tol=1e-6)), b1
    assert d.gamma >= free.gamma * (1 - 1e-4)


def _frozen_movable_poles(aug, d, points: int = 11):
    """(β₁, the movable poles of the loop frozen at β = (β₁, 1 − β₁)) on a grid of two-rule weights."""
    keep = [k for k in range(aug.n_a) if not aug.n <= k < aug.n + aug.n_m]
    for b1 in np.linspace(0, 1, points):
        beta = np.array([b1, 1 - b1])
        A = np.tensordot(beta, aug.A, axes=1) + np.tensordot(beta, aug.Bu, axes=1) @ d.gains(beta)[0]
        yield b1, np.linalg.eigvals(A[np.ix_(keep, keep)])


@pytest.mark.parametrize("condition", ["T1-Q", "quadratic"])
def test_a_damping_sector_puts_every_frozen_loop_above_its_damping(condition):
    """A sector the free design violates (half its least-damped movable pole's angle): the
    constrained design's frozen loops on a weight grid all have ζ ≥ cos θ (eigenvalues, not LMIs)."""
    aug = random_ts_aug(1)
    free = synthesize(aug, condition=condition, mu=0.1)
    lam_free = np.concatenate([_movable_poles(aug, free.gains(b)[0], i) for i, b in enumerate(np.eye(2))])
    worst = float(np.max(np.degrees(np.arctan2(np.abs(lam_free.imag), -lam_free.real))))
    assert worst > 10.0  # the free design has complex poles to damp
    region = PoleRegion(max_angle_deg=0.5 * worst)
    d = synthesize(aug, condition=condition, mu=0.1, pole_region=region)
    assert d.ok and d.constraints["pole_region"]["max_angle_deg"] == region.max_angle_deg
    for b1, lam in _frozen_movable_poles(aug, d):
        assert np.all(np.degrees(np.arctan2(np.abs(lam.imag), -lam.real)) <= region.max_angle_deg + 1e-6), b1


def test_the_reference_models_poles_are_not_constrained(monkeypatch):
    """A_m = -0.5: a decay of 0.8 on the movable modes is feasible; applied to
    every pole (the mutation: the A_m block kept), it is not."""
    aug = random_lti_aug(2)
    region = PoleRegion(min_decay=0.8)
    assert synthesize(aug, condition="quadratic", pole_region=region, throw=False).ok
    import tsdesign.lmi.regions as R

    monkeypatch.setattr(R, "movable_A", lambda aug, region: np.array(aug.A))
    assert not synthesize(aug, condition="quadratic", pole_region=region, throw=False).ok


def test_region_arguments_are_checked():
    for kw, msg in [({"min_decay": -1.0}, "min_decay"), ({"max_radius": 0.0}, "max_radius"),
                    ({"max_angle_deg": 95.0}, "max_angle_deg"), ({"min_decay": 2.0, "max_radius": 1.0}, "above")]:
        with pytest.raises(ValueError, match=msg):
            PoleRegion(**kw)
    assert not PoleRegion().active
    assert math.isclose(-movable_A(random_lti_aug(0), PoleRegion(1.0, 3.0))[0, 3, 3], 2.0)


def _scalar_aug(a: float, b: float, rho: float):
    """ẋ = a x + b u + w, z = [x; ρu]: one state, no reference model (n_m = n_y = 0), so
    every LMI with one Lyapunov matrix is exact and the optimum is known in closed form."""
    from tsdesign.lmi import ReferenceModel
    from tsdesign.lmi.reference import AugmentedTS
    from tsdesign.polytope import TSModel

    return AugmentedTS(A=np.array([[[a]]]), Bu=np.array([[[b]]]), Bw0=np.array([[[1.0]]]),
                       Cz=np.array([[1.0], [0.0]]), Dzu=np.array([[0.0], [rho]]), Er=np.zeros((0, 1)),
                       C=np.zeros((0, 1)), Du=np.zeros((0, 1)), n=1, n_m=0, n_y=0,
                       ts_model=TSModel.from_lti(np.array([[a]]), np.array([[b]])),
                       reference=ReferenceModel([[-1.0]], [[1.0]], [[1.0]]),  # unused: n_m = 0
                       effort_weight=rho, output_names=())


_SCALAR_REGIONS = [
    (None, -2.0),                                # the unconstrained optimum q* = |a| + b²/(ρ²|a|)
    (PoleRegion(min_decay=4.0), -4.0),           # the decay rate binds: the pole moves to −α
    (PoleRegion(max_radius=1.5), -1.5),          # the disk binds: the pole moves to −ρ_max
    (PoleRegion(max_angle_deg=30.0), -2.0),      # a real pole is inside every sector: no cost
]


@pytest.mark.parametrize("condition, region, pole",
                         [(c, r, p) for c in ("lti", "quadratic", "T1-Q") for r, p in _SCALAR_REGIONS])
def test_a_scalar_plant_gets_its_known_optimal_pole_and_gamma(condition, region, pole):
    """u = kx on ẋ = −x + u + w, z = [x; u]: the closed loop s + q (q = 1 − k) has
    ‖T_zw‖∞ = √(1 + (q − 1)²)/q (at ω = 0), least at q* = 2 (γ = 1/√2) and increasing
    beyond it, so a decay rate α > 2 or a radius below 2 puts the optimal pole on the
    region's boundary, and a sector costs nothing.  With one state every condition's
    Lyapunov matrix is a scalar and the region LMIs are exact: γ is the optimum."""
    aug = _scalar_aug(-1.0, 1.0, 1.0)
    d = synthesize(aug, condition=condition, pole_region=region, **({"mu": 0.1} if condition == "T1-Q" else {}))
    assert d.ok
    q = -pole
    optimum = math.sqrt(1.0 + (q - 1.0) ** 2) / q
    assert optimum * (1 - 1e-9) <= d.gamma <= optimum * (1 + 1e-4)
    assert -1.0 + d.K[0][0, 0] == pytest.approx(pole, abs=2e-3 * q)
