"""Membership types I-VII: grades in [0, 1], summing to 1, exact rewrite (hypothesis)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsdesign.fuzzy import TypeI, TypeII, TypeIII, TypeIV, TypeV, TypeVI, TypeVII

GRADE_TOL = 1e-12  # round-off on a membership grade
EXACT_REL = 1e-12  # relative agreement of the fuzzy quantity with its nonlinear term

finite = dict(allow_nan=False, allow_infinity=False)


def _check(mf, x, scale=1.0):
    m1, m2 = mf.grades(x)
    assert -GRADE_TOL <= m1 <= 1 + GRADE_TOL
    assert -GRADE_TOL <= m2 <= 1 + GRADE_TOL
    assert m1 + m2 == pytest.approx(1.0, abs=GRADE_TOL)
    exact = mf.exact(x)
    assert mf.value(x) == pytest.approx(exact, rel=EXACT_REL, abs=EXACT_REL * scale)


@given(st.floats(-40.0, 40.0, **finite))
def test_type_i_arctan(s):
    _check(TypeI(-40.0, 40.0), s, scale=1.0)


def test_type_i_at_zero_is_all_zero_rule():
    assert TypeI(-40, 40).grades(0.0) == (1.0, 0.0)


@given(st.floats(-1.0, 1.0, **finite))
def test_type_ii_arcsin(x):
    _check(TypeII(-1.0, 1.0), x, scale=1.0)


@given(st.floats(0.0, 500.0**2, **finite))
def test_type_iii_sqrt_with_the_bound_on_the_root(x):
    mf = TypeIII(0.0, 500.0)
    _check(mf, x, scale=500.0)
    assert mf.bounds == (0.0, 250000.0)


@given(st.floats(-3.0, 7.0, **finite))
def test_type_iv_identity(x):
    _check(TypeIV(-3.0, 7.0), x, scale=7.0)


@pytest.mark.parametrize("form", ["constant", "tangent-chord"])
@pytest.mark.parametrize("upper", [0.5, 4.8, 960.0])
@settings(max_examples=60)
@given(frac=st.floats(0.0, 1.0, **finite))
def test_type_v_corrected_is_a_true_sector(form, upper, frac):
    mf = TypeV(0.0, upper, form)
    _check(mf, frac * upper, scale=1.0 if form == "constant" else 1e-3 * max(1.0, upper))


def test_type_v_corrected_differs_from_the_printed_form_and_is_a_membership():
    """Eq. (31) as printed, G1 = exp(-x)/(1 - x) and G2 = (1 - x - exp(-x))/(1 - x),
    is >= 1 and <= 0 on 0 < x < 1 (no membership); tsdesign's corrected TypeV
    gives grades in [0, 1] there, summing to 1, and not the printed ones."""
    x = np.linspace(0.05, 0.95, 10)
    g1_printed = np.exp(-x) / (1 - x)
    assert np.all(g1_printed > 1.0)
    for form in ("constant", "tangent-chord"):
        mf = TypeV(0.0, 1.0, form)
        G = np.column_stack(mf.grades(x))
        assert np.all((G >= -GRADE_TOL) & (G <= 1 + GRADE_TOL))
        np.testing.assert_allclose(G.sum(axis=1), 1.0, atol=GRADE_TOL)
        np.testing.assert_allclose(mf.value(x), np.exp(-x), rtol=1e-12)  # still the exact exp(-x)
        assert not np.allclose(G[:, 0], g1_printed)


def test_type_v_rejects_negative_heights_and_unknown_forms():
    with pytest.raises(ValueError, match="x >= 0"):
        TypeV(-1.0, 1.0)
    with pytest.raises(ValueError, match="form must be"):
        TypeV(0.0, 1.0, "quadratic")


@given(st.floats(-math.pi / 2, math.pi / 2, **finite))
def test_type_vi_square(x):
    _check(TypeVI(-math.pi / 2, math.pi / 2), x, scale=3.0)


@given(st.floats(-1.5, 1.5, **finite), st.floats(-40, 40, **finite), st.floats(-5, 5, **finite))
def test_type_vii_affine(x, a, b):
    _check(TypeVII(-1.5, 1.5, a, b), x, scale=abs(a) * 1.5 + abs(b) + 1.0)


def test_bad_bounds_are_rejected():
    with pytest.raises(ValueError, match="lower < upper"):
        TypeIV(1.0, 1.0)
    with pytest.raises(ValueError, match="must be >= 0"):
        TypeIII(-1.0, 2.0)


def test_memberships_broadcast_over_arrays():
    x = np.linspace(-1, 1, 11)
    for mf in (TypeII(-1, 1), TypeIV(-1, 1), TypeVI(-1, 1), TypeVII(-1, 1, 2.0, 1.0), TypeI(-1, 1)):
        np.testing.assert_allclose(mf.value(x), mf.exact(x), rtol=1e-12, atol=1e-15)
