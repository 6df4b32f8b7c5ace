"""Coverage of the dispersions (tsdesign.lmi.coverage, docs/coverage.md): one law certified on
several vertex sets with the same weighting functions.  Checked by the frozen loops' H∞ norms
(python-control, independent of the LMIs) on every covered set and on random plants between them,
by the nominal law failing a covered corner (what the coverage buys; a mutation that drops the
covered LMIs fails here), by γ against the designs of each set alone, by the two assemblies, and
the TP projection against a least-squares fit computed independently."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tsdesign.errors import InvalidInput
from tsdesign.lmi import ReferenceModel, frozen_hinf, model_reference, synthesize
from tsdesign.polytope.tp import tp_project, tp_transform
from tsdesign.polytope.ts_model import GridWeights, TSModel

REF = ReferenceModel([[-0.5]], [[0.5]], [[1.0]])


def _nominal() -> TSModel:
    rng = np.random.default_rng(4)
    A0, B0 = rng.standard_normal((2, 2)), rng.standard_normal((2, 1))
    A = np.stack([A0 + 0.1 * rng.standard_normal((2, 2)) for _ in range(2)])
    B = np.stack([B0 + 0.1 * rng.standard_normal((2, 1)) for _ in range(2)])
    return TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2"), ("u",),
                   premise_states=("x1",))


def _corner(ts: TSModel, sA: float, sB: float) -> TSModel:
    """The same rules and weights, other vertices (an aircraft heavier or lighter, say)."""
    return dataclasses.replace(ts, A=ts.A * sA, B=ts.B * sB)


@pytest.fixture(scope="module")
def systems():
    ts = _nominal()
    corners = [_corner(ts, 1.0, 0.4), _corner(ts, 1.6, 1.0)]  # a weak control input; a faster plant
    aug = model_reference(ts, REF, outputs=["x1"])
    return ts, corners, aug, [model_reference(c, REF, outputs=["x1"]) for c in corners]


@pytest.mark.parametrize("condition", ["quadratic", "T1-Q"])
def test_the_covered_law_holds_its_bound_on_every_set_and_between_them(systems, condition):
    ts, corners, aug, covers = systems
    d = synthesize(aug, condition=condition, coverage=covers, coverage_labels=["weak", "fast"])
    assert d.constraints["coverage"]["covered"] == ["weak", "fast"]
    assert any(name.endswith("@weak") for name in d.margins) and any(name.endswith("@fast") for name in d.margins)
    rng = np.random.default_rng(1)
    plants = [ts, *corners]
    between = []
    for _ in range(4):  # plants inside the hull: sum_v theta_v (A_v, B_v), theta on the simplex
        th = rng.dirichlet(np.ones(3))
        between.append(dataclasses.replace(ts, A=sum(t * p.A for t, p in zip(th, plants, strict=True)),
                                           B=sum(t * p.B for t, p in zip(th, plants, strict=True))))
    for p in plants + between:
        fz = frozen_hinf(d, model_reference(p, REF, outputs=["x1"]), grid=9)
        assert fz["unstable"] == 0 and fz["max"] <= d.gamma * (1 + 1e-4)


def test_the_nominal_law_does_not_cover_the_weak_corner(systems):
    """What coverage buys: the nominal design's loop on the weak-input corner exceeds both its own
    bound and the covered design's (so a covered design that ignored its covers would fail above)."""
    _, _, aug, covers = systems
    d0 = synthesize(aug, condition="quadratic")
    d = synthesize(aug, condition="quadratic", coverage=covers)
    worst0 = frozen_hinf(d0, covers[0], grid=9)["max"]
    assert worst0 > 1.2 * d.gamma and worst0 > 1.2 * d0.gamma
    assert d.gamma > d0.gamma


def test_coverage_costs_at_least_the_hardest_set_alone(systems):
    _, _, aug, covers = systems
    alone = [synthesize(a, condition="quadratic").gamma for a in [aug, *covers]]
    d = synthesize(aug, condition="quadratic", coverage=covers)
    assert d.gamma >= max(alone) * (1 - 1e-6)


@pytest.mark.parametrize("condition, mu", [("quadratic", None), ("T1-Q", 0.3)])
def test_the_direct_and_cvxpy_assemblies_agree_on_a_covered_design(systems, condition, mu):
    _, _, aug, covers = systems
    g = [synthesize(aug, condition=condition, mu=mu, coverage=covers, solver="TSDESIGN-IPM", assembly=a).gamma
         for a in ("cvxpy", "direct")]
    assert g[0] == pytest.approx(g[1], rel=1e-6)


def test_a_sampled_covered_design_holds_on_every_sampled_set(systems):
    _, _, aug, covers = systems
    d = synthesize(aug, condition="quadratic", coverage=covers, sample_time_s=0.05)
    for a in [aug, *covers]:  # frozen_hinf samples each frozen loop exactly (a sampled design's record)
        fz = frozen_hinf(d, a, grid=7)
        assert fz["unstable"] == 0 and fz["max"] <= d.gamma * (1 + 1e-4)


def test_coverage_refuses_what_it_cannot_certify(systems):
    ts, corners, aug, covers = systems
    other_weights = dataclasses.replace(corners[0], modes=[GridWeights("x1", np.array([-1.0, 1.0]),
                                                                       np.array([[0.9, 0.1], [0.1, 0.9]]))])
    with pytest.raises(InvalidInput, match="weighting functions differ"):
        synthesize(aug, condition="quadratic", coverage=[model_reference(other_weights, REF, outputs=["x1"])])
    three = TSModel(np.zeros((2, 3, 3)), np.ones((2, 3, 1)), ts.modes, ("x1", "x2", "x3"), ("u",),
                    premise_states=("x1",))
    with pytest.raises(InvalidInput, match="shape"):
        synthesize(aug, condition="quadratic", coverage=[model_reference(three, REF, outputs=["x1"])])
    with pytest.raises(InvalidInput, match="distinct labels"):
        synthesize(aug, condition="quadratic", coverage=covers, coverage_labels=["a", "a"])
    with pytest.raises(InvalidInput, match="AugmentedTS"):
        synthesize(aug, condition="quadratic", coverage=[corners[0]])
    with pytest.raises(InvalidInput, match="at least one"):
        synthesize(aug, condition="quadratic", coverage=[])


# -- the TP projection of another plant on the nominal weighting functions ----------------------

def _lpv(a: float, b: float, c: float):
    """A(p) = a A0 + b sin(p) A1 + c p² A2 (B constant): c = 0 lies in the span of a rank-2 TP model."""
    rng = np.random.default_rng(3)
    A0, A1, A2 = rng.standard_normal((3, 2, 2))
    B0 = rng.standard_normal((2, 1))

    def lpv(P):
        p = np.asarray(P, dtype=float)[:, 0]
        A = a * A0[None] + b * np.sin(p)[:, None, None] * A1[None] + c * (p**2)[:, None, None] * A2[None]
        return A, np.repeat(B0[None], p.size, axis=0)
    return lpv


def test_a_plant_in_the_span_of_the_weights_is_projected_exactly():
    res = tp_transform(_lpv(1.0, 1.0, 0.0), [(-1.0, 1.0)], 9, keep=2, hull="snnn")
    ts, residual = tp_project(res, _lpv(1.5, 0.5, 0.0))
    assert residual["max_2norm"] < 1e-10
    grid = res.grid[0][:, None]
    A_want, _ = _lpv(1.5, 0.5, 0.0)(grid)
    np.testing.assert_allclose(ts.evaluate(grid)[0], A_want, atol=1e-10)
    assert ts.modes == res.ts_model.modes


def test_the_projection_is_the_least_squares_fit_on_the_weights():
    """Outside the span, the vertices are the least-squares fit of the samples by W (lstsq)."""
    res = tp_transform(_lpv(1.0, 1.0, 0.0), [(-1.0, 1.0)], 9, keep=2, hull="snnn")
    other = _lpv(1.0, 1.0, 0.8)
    ts, residual = tp_project(res, other)
    W = res.ts_model.modes[0].values  # (9, r)
    A, B = other(res.grid[0][:, None])
    S = np.concatenate([A, B], axis=-1).reshape(9, -1)
    V, *_ = np.linalg.lstsq(W, S, rcond=None)
    np.testing.assert_allclose(np.concatenate([ts.A, ts.B], axis=-1).reshape(W.shape[1], -1), V, atol=1e-10)
    fit = (W @ V).reshape(9, 2, 3)
    want = np.max(np.linalg.norm(np.concatenate([A, B], axis=-1) - fit, ord=2, axis=(1, 2)))
    assert residual["max_2norm"] == pytest.approx(want, rel=1e-9) and want > 1e-3


@pytest.mark.slow
def test_a_covered_recipe_design_records_checks_and_reports_every_corner(tmp_path):
    """`[lmi.coverage]` end to end (the F-16 demo, quadratic, mass ±6 %, a short time scale): the
    record lists the corners with their fit residuals, the frozen-loop check holds γ on each, the
    verdict gives each corner's all-loop margins, and the report and its scope row say so."""
    import json

    from tsdesign import run_design
    from tsdesign.recipe import load_recipe

    text = load_recipe("f16_mrc_hinf").path.read_text().replace('condition = "T1-Q"', 'condition = "quadratic"', 1)
    text = text.replace("[controller]", '[lmi.coverage]\n"mass.mass_slug" = [600.0, 680.0]\n\n[controller]', 1)
    text = text.replace("grid = 11 ", "grid = 5 ", 1)  # a coarser polytope: the corners are what is tested
    path = tmp_path / "f16_covered.toml"
    path.write_text(text)
    run = run_design(path, tmp_path / "out", t_final_scale=0.1)
    res = json.loads((tmp_path / "out" / "results.json").read_text())
    cov = res["design"]["constraints"]["coverage"]
    assert cov["covered"] == ["mass_slug=600", "mass_slug=680"] and cov["vertex_sets"] == 3
    assert all(0 < c["projection_residual"]["relative_frobenius"] < 0.5 for c in cov["corners"])
    gamma = run.design.gamma
    assert set(res["frozen_hinf"]["coverage"]) == set(cov["covered"])
    assert all(v["unstable"] == 0 and v["max"] <= gamma * (1 + 1e-4) for v in res["frozen_hinf"]["coverage"].values())
    corners = res["engineering"]["coverage"]
    assert set(corners) == set(cov["covered"]) and all("all actuators" in v for v in corners.values())
    html = (tmp_path / "out" / "report.html").read_text()
    assert "covered corners" in html and "every plant in the convex hull" in html
