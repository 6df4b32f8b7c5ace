"""Recipes: validation on load, and the polytope stage from the command line."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from tsdesign.cli import main
from tsdesign.errors import ModelDefinitionError
from tsdesign.recipe import load_recipe, split_unit

BASE = """
[recipe]
name = "t"
[plant]
aircraft = "f16"
[polytope]
method = "tp"
grid = 5
keep = 1
[polytope.domain]
V_m_s = [100.0, 160.0]
alpha_deg = [-10.0, 15.0]
theta_deg = [-10.0, 15.0]
h_m = [2000.0, 4100.0]
"""


def _write(tmp_path, text):
    p = tmp_path / "r.toml"
    p.write_text(text)
    return p


def test_paper_recipe_loads_in_si():
    r = load_recipe("f16_mrc_hinf")
    assert r.plant.aircraft == "f16" and r.polytope.method == "tp"
    assert r.polytope.params == ("V", "alpha", "theta", "h")
    assert r.polytope.domain[1] == pytest.approx((-math.pi / 18, math.pi / 12))
    assert r.polytope.grid == (11, 11, 11, 11) and r.polytope.keep == (1, 1, 1, 1)


def test_split_unit():
    assert split_unit("alpha_deg") == ("alpha", math.pi / 180)
    assert split_unit("q_deg_s") == ("q", math.pi / 180)
    assert split_unit("V_m_s") == ("V", 1.0)
    assert split_unit("h_m") == ("h", 1.0)
    with pytest.raises(ModelDefinitionError, match="unit"):
        split_unit("alpha")


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace('method = "tp"', 'method = "tpp"'), "polytope.method"),
    (lambda s: s.replace("grid = 5", "grid = [5, 5]"), "polytope.grid"),
    (lambda s: s.replace("keep = 1", "keep = 1\nhul = 'snnn'"), "polytope.hul"),
    (lambda s: s.replace("V_m_s = [100.0, 160.0]", "V_m_s = [160.0, 100.0]"), "lower < upper"),
    (lambda s: s.replace("V_m_s", "V"), "unit"),
    (lambda s: s.replace('aircraft = "f16"', ""), "plant.aircraft"),
    (lambda s: s + "\n[lmii]\nx = 1\n", "unknown section"),
    (lambda s: s.replace("keep = 1", 'keep = 1\nhull = "box"'), "polytope.hull"),
])
def test_recipe_errors_name_the_key(tmp_path, edit, message):
    with pytest.raises(ModelDefinitionError, match=message):
        load_recipe(_write(tmp_path, edit(BASE)))


def test_cli_polytope_prints_and_writes(tmp_path, capsys):
    recipe = _write(tmp_path, BASE)
    assert main(["polytope", str(recipe), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "16 vertices" in out and "sigma[alpha]" in out and "off-grid error" in out
    for f in ("ts_model.npz", "ts_model.json", "weights.png", "polytope.json"):
        assert (tmp_path / "out" / f).is_file()


def test_cli_polytope_sector_method_on_the_a310(tmp_path, capsys):
    text = """
[recipe]
name = "a310 sector"
[plant]
aircraft = "a310"
options = { attitude = "euler" }
channel = "longitudinal"
[polytope]
method = "sector"
[polytope.trim]
gear_height_m = 500.0
[polytope.deviation_box]
u_m_s = [-10.0, 10.0]
w_m_s = [-5.0, 5.0]
q_deg_s = [-5.0, 5.0]
theta_deg = [-8.0, 8.0]
h_m = [-200.0, 200.0]
epr_1 = [-0.2, 0.2]
de_deg = [-10.0, 10.0]
"""
    assert main(["polytope", str(_write(tmp_path, text)), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "premises" in out and "exactness" in out
    assert (tmp_path / "o" / "ts_model.npz").is_file()


def test_cli_reports_recipe_errors_in_one_line(tmp_path, capsys):
    assert main(["polytope", str(_write(tmp_path, BASE.replace("grid = 5", "grid = 1")))]) == 2
    err = capsys.readouterr().err
    assert "polytope.grid" in err and err.count("\n") == 1


@pytest.mark.parametrize("extra, match", [
    ('[reference]\noutputs = ["V", 3]\nA_m = [[-1.0]]\nB_m = [[1.0]]\nC_m = [[1.0]]\n',
     r"'reference.outputs' must be a list of strings"),
    ('[reference]\noutputs = ["V"]\nA_m = [[-1.0]]\nB_m = [[1.0, 0.0]]\nC_m = [[1.0]]\n',
     r"'reference.B_m' must be 1 x 1"),
    ('manoeuvres = [1, 2]\n[reference]\noutputs = ["V"]\nA_m = [[-1.0]]\nB_m = [[1.0]]\nC_m = [[1.0]]\n'
     '[simulation]\ninitial = { V_m_s = 130.0, h_m = 3000.0 }\n', r"'manoeuvres' must be a list of tables"),
    ('[reference]\noutputs = ["V"]\nA_m = [[-1.0]]\nB_m = [[1.0]]\nC_m = [[1.0]]\n'
     '[simulation]\ninitial = { V_m_s = 130.0, h_m = 3000.0 }\n'
     '[[manoeuvres]]\nname = "m"\nt_final_s = 10.0\ntypo = 1\n', r"'manoeuvres\[0\].typo'"),
])
def test_later_sections_name_the_bad_field_at_load_time(tmp_path, extra, match):
    """Every section is validated when the recipe is loaded, before any expensive step."""
    with pytest.raises(ModelDefinitionError, match=match):
        load_recipe(_write(tmp_path, extra + BASE if extra.startswith("manoeuvres") else BASE + extra))


@pytest.mark.parametrize("region, match", [
    ("{ max_angle_deg = 95.0 }", r"'lmi.pole_region.max_angle_deg'"),
    ("{ max_radius_rad_s = -1.0 }", r"'lmi.pole_region.max_radius_rad_s'"),
    ("{ max_radius = 10.0 }", r"unknown field\(s\) 'lmi.pole_region.max_radius'"),
])
def test_pole_region_fields_are_checked_at_load(tmp_path, region, match):
    text = load_recipe("f16_gs_vs_pdc").path.read_text()
    text = text.replace('phi = 0.5                        #', f'pole_region = {region}\nphi = 0.5  #')
    with pytest.raises(ModelDefinitionError, match=match):
        load_recipe(_write(tmp_path, text))


def test_pole_region_and_variants_are_read():
    r = load_recipe("f16_gs_vs_pdc")
    assert r.require("lmi").pole_region is None
    v = {x.name: x for x in r.baselines.variants}
    q = v["quadratic, poles within 10 rad/s, V 1.2, h 2"]
    assert q.pole_region.max_radius == 10.0 and q.output_weights == {"V": 1.2, "h": 2.0}
    t = v["T1-Q, poles within 8 rad/s, V 2.5, h 3, throttle 3"]
    assert t.pole_region.max_radius == 8.0 and t.output_weights == {"V": 2.5, "h": 3.0}
    assert t.input_weights == {"throttle": 3.0, "elevator": 1.0}


def test_a_variant_with_output_weights_keeps_the_recipes_input_weights(tmp_path):
    """A [[baselines.variants]] entry replaces the output weights only: the
    [lmi] input weights (here 3 on the throttle) stay in its design model."""
    import numpy as np

    from tsdesign.lmi import ReferenceModel
    from tsdesign.stages import augmented_model, build_polytope

    text = load_recipe("f16_gs_vs_pdc").path.read_text()
    assert text.count("\neffort_weight = 10.0\n") == 1
    path = tmp_path / "weighted.toml"
    weighted = "\neffort_weight = 10.0\ninput_weights = { throttle = 3.0 }\n"
    path.write_text(text.replace("\neffort_weight = 10.0\n", weighted))
    rec = load_recipe(path)
    step = build_polytope(rec, progress=False)
    rs = rec.require("reference")
    ref = ReferenceModel(rs.A_m, rs.B_m, rs.C_m)
    base, variant = augmented_model(rec, step, ref), augmented_model(rec, step, ref, output_weights=[1.5, 1.0])
    n_y = len(rs.outputs)
    np.testing.assert_array_equal(variant.Dzu[n_y:], base.Dzu[n_y:])  # the effort rows: W_u unchanged
    thr, elev = (step.ts_model.input_names.index(u) for u in ("throttle", "elevator"))
    assert base.Dzu[n_y + thr, thr] == 3.0 * base.Dzu[n_y + elev, elev]
    np.testing.assert_allclose(variant.Cz[:n_y], np.diag([1.5, 1.0]) @ base.Cz[:n_y])  # the output rows reweighted


def test_a_variant_can_price_its_inputs_itself(tmp_path):
    """``input_weights`` in a variant replaces the [lmi] ones for that design only;
    an unknown input name is refused with the field named."""
    import numpy as np

    from tsdesign.lmi import ReferenceModel
    from tsdesign.stages import augmented_model, build_polytope

    text = load_recipe("f16_gs_vs_pdc").path.read_text()
    anchor = 'name = "T1-Q, poles within 10 rad/s"\n'
    assert text.count(anchor) == 1
    path = tmp_path / "priced.toml"
    path.write_text(text.replace(anchor, anchor + "input_weights = { throttle = 2.0 }\n"))
    rec = load_recipe(path)
    v = {x.name: x for x in rec.baselines.variants}
    assert v["T1-Q, poles within 10 rad/s"].input_weights == {"throttle": 2.0}
    assert v["quadratic, poles within 10 rad/s, V 1.2, h 2"].input_weights is None
    step = build_polytope(rec, progress=False)
    rs = rec.require("reference")
    ref = ReferenceModel(rs.A_m, rs.B_m, rs.C_m)
    names = step.ts_model.input_names
    w = [2.0 if u == "throttle" else 1.0 for u in names]
    base, priced = augmented_model(rec, step, ref), augmented_model(rec, step, ref, input_weights=w)
    n_y = len(rs.outputs)
    np.testing.assert_allclose(priced.Dzu[n_y:], np.diag(w) @ base.Dzu[n_y:])
    np.testing.assert_array_equal(priced.Cz, base.Cz)
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(anchor, anchor + "input_weights = { thrust = 2.0 }\n"))
    assert main(["compare", str(bad), "--out", str(tmp_path / "out")]) != 0
    assert not (tmp_path / "out").exists()


def test_a_gain_bound_table_becomes_the_designs_bound(tmp_path):
    """[lmi.gain_bound] parses into a GainBound with its SI sizes; a bad size names its field."""
    from tsdesign.lmi import GainBound

    text = load_recipe("f16_mrc_hinf").path.read_text().replace(
        "[controller]", "[lmi.gain_bound]\nkappa = 10.0\ninputs = { elevator = 0.35 }\nstates = { h = 20.0 }\n\n"
        "[controller]", 1)
    r = load_recipe(_write(tmp_path, text))
    assert r.lmi.gain_bound == GainBound(10.0, {"elevator": 0.35}, {"h": 20.0})
    with pytest.raises(ModelDefinitionError, match=r"gain_bound.inputs.elevator"):
        load_recipe(_write(tmp_path, text.replace("elevator = 0.35", "elevator = -1.0")))
    with pytest.raises(ModelDefinitionError, match=r"gain_bound.kappa"):
        load_recipe(_write(tmp_path, text.replace("kappa = 10.0", "kappa = 0.0")))


def test_a_disturbance_table_becomes_the_augmented_systems_input(tmp_path):
    """[lmi.disturbance] puts one column of B_w per named disturbance into the augmented system;
    h2_bound needs a disturbance and a condition of one Lyapunov matrix; a state the TS model does
    not have is refused, naming it."""
    from tsdesign.lmi import ReferenceModel
    from tsdesign.stages import augmented_model, build_polytope

    base = load_recipe("f16_mrc_hinf").path.read_text()
    text = base.replace("[controller]", "[lmi.disturbance]\ngust_alpha = { alpha = 1.0, q = -0.5 }\n\n"
                        "[controller]", 1)
    rec = load_recipe(_write(tmp_path, text))
    assert rec.lmi.disturbance == {"gust_alpha": {"alpha": 1.0, "q": -0.5}} and rec.lmi.h2_bound is None
    step = build_polytope(rec, progress=False)
    rs = rec.require("reference")
    aug = augmented_model(rec, step, ReferenceModel(rs.A_m, rs.B_m, rs.C_m))
    names = step.ts_model.state_names
    col = np.zeros(len(names))
    col[names.index("alpha")], col[names.index("q")] = 1.0, -0.5
    assert aug.disturbance_names == ("gust_alpha",)
    np.testing.assert_array_equal(aug.disturbance_columns()[:, :len(names), 0], np.broadcast_to(col, (aug.r, col.size)))
    with pytest.raises(ModelDefinitionError, match="one Lyapunov matrix"):
        load_recipe(_write(tmp_path, text.replace('condition = "T1-Q"', 'condition = "T1-Q"\nh2_bound = 1.0')))
    with pytest.raises(ModelDefinitionError, match=r"lmi.h2_bound' needs the disturbance"):
        load_recipe(_write(tmp_path, base.replace('condition = "T1-Q"', 'condition = "quadratic"\nh2_bound = 1.0')))
    quad = load_recipe(_write(tmp_path, text.replace('condition = "T1-Q"', 'condition = "quadratic"\nh2_bound = 2.5')))
    assert quad.lmi.h2_bound == 2.5
    bad = load_recipe(_write(tmp_path, text.replace("q = -0.5", "beta = -0.5")))
    with pytest.raises(ModelDefinitionError, match=r"gust_alpha: \['beta'\] are not states"):
        augmented_model(bad, step, ReferenceModel(rs.A_m, rs.B_m, rs.C_m))


def test_a_sampled_design_flies_at_its_own_period(tmp_path):
    """[lmi] sample_time_s gives the controller its period; a different [controller] period, a
    condition without a sampled form, or a pole region beside it are refused, naming the field."""
    base = load_recipe("f16_mrc_hinf").path.read_text()
    quad = base.replace('condition = "T1-Q"', 'condition = "quadratic"\nsample_time_s = 0.04')
    r = load_recipe(_write(tmp_path, quad))
    assert r.lmi.sample_time_s == 0.04 and r.controller.sample_time_s == 0.04
    same = quad.replace('offsets = "fixed"', 'offsets = "fixed"\nsample_time_s = 0.04')
    assert load_recipe(_write(tmp_path, same)).controller.sample_time_s == 0.04
    with pytest.raises(ModelDefinitionError, match=r"controller.sample_time_s' = 0.02 differs"):
        load_recipe(_write(tmp_path, quad.replace('offsets = "fixed"', 'offsets = "fixed"\nsample_time_s = 0.02')))
    with pytest.raises(ModelDefinitionError, match=r"lmi.sample_time_s' \(a sampled design\)"):
        load_recipe(_write(tmp_path, base.replace('condition = "T1-Q"', 'condition = "T1-Q"\nsample_time_s = 0.04')))
    with pytest.raises(ModelDefinitionError, match="cannot be combined with pole_region"):
        load_recipe(_write(tmp_path, quad.replace("[controller]", "[lmi.pole_region]\nmin_decay_rad_s = 0.1\n\n"
                                                  "[controller]", 1)))


def test_an_observer_table_is_read_and_its_measured_set_checked_before_the_design(tmp_path):
    """[controller] observer: the measured TS states and the decay; an unmeasured premise is one
    line naming the field before any LMI (exit 2, no output folder)."""
    base = load_recipe("f16_mrc_hinf").path.read_text()
    text = base.replace('offsets = "fixed"', 'offsets = "fixed"\nobserver = { measured = ["V", "alpha", "theta", "h"], '
                        'decay_rad_s = 2.0 }', 1)
    r = load_recipe(_write(tmp_path, text))
    assert r.controller.observer.measured == ("V", "alpha", "theta", "h") and r.controller.observer.decay_rad_s == 2.0
    bad = _write(tmp_path, text.replace('"V", "alpha", "theta", "h"', '"V", "theta", "h"'))
    assert main(["design", str(bad), "--out", str(tmp_path / "o1")]) == 2
    assert not (tmp_path / "o1").exists()
    with pytest.raises(ModelDefinitionError, match="controller.observer.measured' must name"):
        load_recipe(_write(tmp_path, text.replace('measured = ["V", "alpha", "theta", "h"]', 'measured = []')))
    sampled = text.replace('condition = "T1-Q"', 'condition = "quadratic"\nsample_time_s = 0.04')
    with pytest.raises(ModelDefinitionError, match="controller.observer' with 'lmi.sample_time_s'"):
        load_recipe(_write(tmp_path, sampled))


def test_a_landing_recipe_refuses_what_its_runtime_does_not_fly(tmp_path):
    """The landing runtime flies continuous laws: a sampled law in a [landing] recipe would be
    certified one way and flown another, so it is refused at load, naming the field; an observer
    is flown (it feeds a TS/LMI law: refused beside the benchmark's baseline), and its law_reads is
    one of two words."""
    text = load_recipe("a310_autoland").path.read_text()
    with pytest.raises(ModelDefinitionError, match="field 'controller.sample_time_s': the landing runtime flies "
                                                   "continuous"):
        load_recipe(_write(tmp_path, text.replace("[controller]", "[controller]\nsample_time_s = 0.04", 1)))
    observed = text.replace("[controller]", '[controller]\nobserver = { measured = ["u", "w", "h"], '
                                            'law_reads = "measured" }', 1)
    assert load_recipe(_write(tmp_path, observed)).controller.observer.law_reads == "measured"
    with pytest.raises(ModelDefinitionError, match="'controller.observer.law_reads' must be one of "
                                                   r"\['estimate', 'measured'\], got 'true'"):
        load_recipe(_write(tmp_path, observed.replace('law_reads = "measured"', 'law_reads = "true"')))
    with pytest.raises(ModelDefinitionError, match="'controller.observer.model_only' names unmeasured states "
                                                   r"the observer estimates by its model alone; \['h'\] are in"):
        load_recipe(_write(tmp_path, observed.replace('law_reads = "measured"', 'model_only = ["h"]')))
    base = load_recipe("a310_calc_baseline").path.read_text()  # (it has no [controller] of its own)
    with_obs = base + '\n[controller]\nobserver = { measured = ["u", "w", "h"] }\n'
    with pytest.raises(ModelDefinitionError, match="field 'controller.observer': the benchmark's baseline"):
        load_recipe(_write(tmp_path, with_obs))


def test_rate_weights_are_read_and_need_the_actuators_in_the_model(tmp_path):
    base = load_recipe("f16_mrc_hinf").path.read_text()
    text = base.replace("effort_weight = 10.0\n", "effort_weight = 10.0\nactuator_lags = true\n"
                        "rate_weights = { elevator = 1.0 }\n", 1)
    assert load_recipe(_write(tmp_path, text)).lmi.rate_weights == {"elevator": 1.0}
    with pytest.raises(ModelDefinitionError, match="lmi.rate_weights' weighs the actuators' rates"):
        load_recipe(_write(tmp_path, text.replace("actuator_lags = true\n", "")))


def test_coverage_is_read_and_every_corner_is_checked_before_any_work(tmp_path, capsys):
    """[lmi.coverage]: aircraft keys with [low, high]; a bad range, too many keys, or a corner the
    aircraft file refuses stop the design with one line naming the field, before any sampling."""
    from tsdesign.stages import coverage_corners

    base = load_recipe("f16_mrc_hinf").path.read_text()
    cov = '[lmi.coverage]\n"mass.mass_slug" = [600.0, 680.0]\n"mass.xcg_mac" = [0.30, 0.38]\n\n[controller]'
    rec = load_recipe(_write(tmp_path, base.replace("[controller]", cov, 1)))
    assert rec.lmi.coverage == {"mass.mass_slug": (600.0, 680.0), "mass.xcg_mac": (0.30, 0.38)}
    corners = coverage_corners(rec)
    assert [c[1] for c in corners] == [{"mass.mass_slug": a, "mass.xcg_mac": b}
                                       for a in (600.0, 680.0) for b in (0.30, 0.38)]
    assert corners[0][0] == "mass_slug=600 xcg_mac=0.3"
    with pytest.raises(ModelDefinitionError, match=r"lmi.coverage.mass.mass_slug' must have lower < upper"):
        load_recipe(_write(tmp_path, base.replace("[controller]", cov.replace("[600.0, 680.0]", "[680.0, 600.0]"), 1)))
    four = cov.replace('[lmi.coverage]\n', '[lmi.coverage]\n"a.b" = [0, 1]\n"c.d" = [0, 1]\n')
    with pytest.raises(ModelDefinitionError, match="1 to 3 aircraft keys"):
        load_recipe(_write(tmp_path, base.replace("[controller]", four, 1)))
    observed = base.replace("[controller]", cov, 1).replace('offsets = "fixed"', 'offsets = "fixed"\nobserver = '
                                                           '{ measured = ["V", "alpha", "theta", "h"] }', 1)
    with pytest.raises(ModelDefinitionError, match="controller.observer' with 'lmi.coverage'"):
        load_recipe(_write(tmp_path, observed))
    # the law reading its measured states, the others estimated by their model alone: admitted (the
    # design then checks the corners' rows of those states, tsdesign.lmi.observer.observer_covers)
    modelled = observed.replace('"h"] }', '"h"], law_reads = "measured", model_only = ["q"] }', 1)
    assert load_recipe(_write(tmp_path, modelled)).controller.observer.model_only == ("q",)
    unknown = _write(tmp_path, base.replace("[controller]", cov.replace("mass.xcg_mac", "mass.xcg_typo"), 1))
    with pytest.raises(ModelDefinitionError, match="lmi.coverage': the corner"):
        coverage_corners(load_recipe(unknown))
    capsys.readouterr()
    assert main(["design", str(unknown), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lmi.coverage" in err[0] and "xcg_typo" in err[0]
    assert not (tmp_path / "o").exists()


def test_command_weights_are_read_and_refused_where_they_are_not_written(tmp_path):
    base = load_recipe("f16_mrc_hinf").path.read_text().replace('condition = "T1-Q"', 'condition = "quadratic"', 1)
    line = 'command_weights = { elevator = { gain = 2.0, corner_rad_s = 12.6 } }\n'
    text = base.replace("effort_weight = 10.0\n", "effort_weight = 10.0\n" + line, 1)
    assert load_recipe(_write(tmp_path, text)).lmi.command_weights == {"elevator": (2.0, 12.6)}
    with pytest.raises(ModelDefinitionError, match="command_weights' is available with the conditions"):
        load_recipe(_write(tmp_path, text.replace('condition = "quadratic"', 'condition = "T1-Q"')))
    with pytest.raises(ModelDefinitionError, match="cannot be combined with sample_time_s"):
        load_recipe(_write(tmp_path, text.replace(line, line + "sample_time_s = 0.04\n")))
    with pytest.raises(ModelDefinitionError, match="corner_rad_s"):
        load_recipe(_write(tmp_path, text.replace("corner_rad_s = 12.6", "corner_rad_s = 0.0")))
    from tsdesign.stages import command_weights_of

    rec = load_recipe(_write(tmp_path, text.replace("elevator = {", "de = {")))
    step = SimpleNamespace(input_names=("throttle", "elevator"))
    with pytest.raises(ModelDefinitionError, match=r"lmi.command_weights': \['de'\] are not inputs"):
        command_weights_of(rec.lmi.command_weights, step, rec.path.name)


def test_a_coverage_corner_that_does_not_trim_is_one_line_naming_the_corner(tmp_path, capsys):
    """A corner the aircraft cannot fly over the polytope's domain (the covered A310 autoland at
    0.84 kg/m^3 and 180 t: 30 deg of incidence at the domain's slowest ground speed): one line naming
    the table and the corner, exit 2, no output folder."""
    base = load_recipe("a310_autoland_covered").path.read_text()
    text = base.replace('"mass.xcg_percent_mac" = [15.0, 41.0]',
                        '"mass.xcg_percent_mac" = [15.0, 41.0]\n"atmosphere.density_kg_m3" = [0.84, 1.68]', 1)
    capsys.readouterr()
    assert main(["landing", str(_write(tmp_path, text)), "--runs", "2", "--out", str(tmp_path / "o")]) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if "error" in line]
    assert len(err) == 1 and "lmi.coverage" in err[0] and "0.84" in err[0] and "narrow the range" in err[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")  # the slow observer's solve (cvxpy's words)
def test_an_observer_whose_model_only_state_differs_on_a_corner_stops_the_design_before_the_lmis(tmp_path, capsys):
    """[controller] observer with [lmi.coverage]: the F-16's pitch rate q estimated by the model alone
    reads the other states (q' = M_alpha alpha + ...), so the nominal observer's estimate of it would
    not serve the law on the covered corners (tsdesign.lmi.observer.observer_covers): the design stops
    with one line naming the field, exit 2, before any LMI and with no output folder."""
    base = load_recipe("f16_mrc_hinf").path.read_text()
    cov = '[lmi.coverage]\n"mass.mass_slug" = [600.0, 680.0]\n\n[controller]'
    text = base.replace("[controller]", cov, 1).replace(
        'offsets = "fixed"', 'offsets = "fixed"\nobserver = { measured = ["V", "alpha", "theta", "h"], '
        'decay_rad_s = 0.05, law_reads = "measured", model_only = ["q"] }', 1)
    capsys.readouterr()
    assert main(["design", str(_write(tmp_path, text)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "controller.observer' with 'lmi.coverage'" in err[0]
    assert "the model-only states' rows read the other states" in err[0]  # q' reads alpha, V, ...
    assert not (tmp_path / "o").exists()


def test_every_shipped_recipe_loads():
    """Each synthesis/*.toml passes the loader's checks (every key known, every value in range, the
    combinations allowed): a shipped recipe that stopped loading would fail only when designed."""
    from tsdesign._paths import resolve_data_file

    folder = resolve_data_file("f16_mrc_hinf", "synthesis").parent
    paths = sorted(folder.glob("*.toml"))
    assert len(paths) >= 10
    for p in paths:
        assert load_recipe(p).path.name == p.name
    # the rudder recipe is the measured one with the rudder's certified deviation at its +-30 deg travel
    base, rudder = (load_recipe(n).lmi.input_bounds.bounds for n in ("a310_autoland_measured",
                                                                    "a310_autoland_measured_rudder"))
    assert rudder.limits["dr"] == pytest.approx(math.radians(30.0)) == 2 * base.limits["dr"]
    assert rudder.limits["da"] == base.limits["da"] and rudder.initial_box == base.initial_box
    # the flare recipe is the rudder one (the same LMIs) with each run's flare scaled by its ground speed
    r, f = load_recipe("a310_autoland_measured_rudder"), load_recipe("a310_autoland_measured_flare")
    assert f.lmi == r.lmi and f.polytope == r.polytope and f.landing.flare_time_s == 9.5
    assert r.landing.flare_time_s == 0.0 and dataclasses.replace(f.landing, flare_time_s=0.0) == r.landing
    # the c.g. recipe is the flare one with its certificate over Table 5's c.g. range
    g = load_recipe("a310_autoland_measured_cg")
    assert g.lmi.coverage == {"mass.xcg_percent_mac": (15.0, 41.0)}
    assert dataclasses.replace(g.lmi, coverage=None) == f.lmi and g.polytope == f.polytope and g.landing == f.landing
    assert g.controller == f.controller
    # the lateral recipe is the c.g. one with its lateral error weighted 3
    lat = load_recipe("a310_autoland_measured_lateral")
    assert lat.lmi.output_weights == {"psi": 10.0, "y": 3.0}
    assert dataclasses.replace(lat.lmi, output_weights=g.lmi.output_weights) == g.lmi
    assert lat.polytope == g.polytope and lat.landing == g.landing and lat.controller == g.controller
