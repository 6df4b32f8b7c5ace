"""Bad input at the command line: one clear line naming the thing, exit code 2,
no traceback, no output written.  A table: command, expected fragment."""

from __future__ import annotations

import pytest

from tsdesign.cli import main

CASES = [
    (["trim", "f16", "--airspeed", "150", "--altitude", "3000", "--gamma-deg", "89"],
     "needs throttle 1.126, beyond its position limits"),
    (["trim", "f16", "--airspeed", "490", "--altitude", "0"], "Mach 1.440, beyond the thrust tables"),
    (["trim", "f16", "--airspeed", "5"], "--altitude is required"),
    (["trim", "f16", "--airspeed", "150", "--altitude", "3000", "--gear-height", "5"], "--gear-height does not apply"),
    (["trim", "nope"], "known: a310, f16 (in"),
    (["validate", "f16", "--out", "{tmp}/v"], "is a 'f16' plant, not 'a310'"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--time-scale", "0"], "--time-scale"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}"], "missing ['controller.npz'"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--input-delay-s", "-0.1"], "--input-delay-s must be a positive number"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--input-gain", "elevator"], "must be NAME=FACTOR"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--input-gain", "elevator=x2"], "must be NAME=FACTOR"),
    (["analyze", "f16_gs_vs_pdc", "{tmp}"], "missing ['controller.npz'"),
    (["risk", "a310_autoland", "--event", "nope"], "no risk 'nope'; Table 6's are"),
    (["worst-case", "a310_autoland", "--requirement", "nope"], "--requirement 'nope' is not one of"),
    (["landing", "a310_autoland", "--limit", "crosswind=20"], "--limit crosswind: not one of"),
    (["landing", "a310_autoland", "--limit", "crosswind_kt=99"], "must be a number in [-60, 60]"),
    (["landing", "a310_autoland", "--limit", "crosswind_kt"], "must be NAME=VALUE"),
    (["landing", "a310_autoland", "--protocol", "calc"],
     "refused under protocol 'calc' (the measured-output rule"),
    (["landing", "a310_autoland", "--protocol", "calc", "--dispersions", "campaign"],
     "--dispersions campaign: protocol 'calc' disperses the runs by 'calc'"),
    (["polytope", "a310_calc_baseline"], "section [polytope] is missing"),
    (["analyze", "a310_autoland"], "CONTROLLER (the folder of the saved law) is needed"),
    (["analyze", "a310_calc_baseline", "reports/x"], "no saved controller: give the recipe alone"),
    (["design", "a310_calc_baseline"], "is missing (needed to design and fly)"),
    (["crosswind", "a310_autoland"], "the crosswind capability is read on the 'calc' dispersions"),
    (["crosswind", "a310_calc_baseline", "--levels", "30,20"], "must be increasing numbers of knots"),
    (["crosswind", "a310_calc_baseline", "--levels", "x"], "must be increasing numbers of knots separated"),
    (["landing", "a310_autoland", "--crosswind-max-kt", "30"], "widens the range of the 'calc' dispersions"),
    (["landing", "a310_calc_baseline", "--crosswind-max-kt", "90"], "crosswind_max_kt must be a number in (0, 60]"),
    (["landing", "a310_calc_baseline", "--dispersions", "campaign"],
     "--dispersions campaign: protocol 'calc' disperses the runs by 'calc'"),
    (["worst-case", "a310_autoland", "--requirement", "sink_rate_m_s", "--budget", "10"], "--budget must be"),
    (["worst-case", "a310_autoland", "--requirement", "sink_rate_m_s", "--out", "/proc/x"], "cannot be made in /proc"),
    (["risk", "a310_autoland", "--method", "guess"], "--method must be 'subset', 'importance' or 'both'"),
    (["risk", "a310_autoland", "--target-p", "2"], "--target-p must be a probability"),
    (["risk", "a310_autoland", "--runs-per-level", "55"], "--runs-per-level must be a multiple of 10"),
    (["risk", "a310_autoland", "--out", "/proc/tsdesign-x"], "a folder cannot be made in /proc"),
    (["analyze", "f16_mrc_hinf", "{tmp}", "--out", "/proc/tsdesign-x"], "a folder cannot be made in /proc"),
    (["polytope", "f16_mrc_hinf", "--out", "{tmp}/file"], "is an existing file"),
    (["table", "{tmp}"], "no such results file"),
    (["design", "f16_mrc_hinf", "--workers", "0", "--out", "{tmp}/d"], "--workers must be an integer >= 1"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--time-scale", "nan"], "--time-scale"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--time-scale", "-1"], "--time-scale"),
    (["landing", "f16_mrc_hinf", "--out", "{tmp}/l"], "section [landing] is missing"),
    (["landing", "a310_autoland", "--runs", "0", "--out", "{tmp}/l"], "--runs must be an integer >= 1"),
    (["landing", "a310_autoland", "--workers", "0", "--out", "{tmp}/l"], "--workers must be an integer >= 1"),
    # destinations and arguments checked before the work
    (["design", "f16_mrc_hinf", "--out", "/proc/tsdesign-x"], "a folder cannot be made in /proc"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--out", "{tmp}/missing/x.json"], "its folder"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--out", "/proc/tsdesign-x"], "a folder cannot be made in /proc"),
    (["landing", "a310_autoland", "--batch-size", "0", "--out", "{tmp}/l"], "--batch-size must be an integer >= 1"),
    (["landing", "a310_autoland", "--scheduler", "tcp://127.0.0.1:9", "--out", "{tmp}/l"],
     "no Dask scheduler answers there"),
    (["landing", "a310_autoland", "--scheduler", "nowhere", "--out", "{tmp}/l"], "expected tcp://HOST:PORT"),
    # work that cannot fit: its cost named, before it starts
    (["landing", "a310_autoland", "--runs", "100000000000", "--out", "{tmp}/l"],
     "the records of 100000000000 landings"),
    (["design", "f16_mrc_hinf", "--time-scale", "1e9", "--out", "{tmp}/d"], "--time-scale = 1000000000.0"),
    # files that are not what they should be
    (["design", "{tmp}", "--out", "{tmp}/d"], "is a folder, expected a .toml file"),
    (["design", "{tmp}/utf16.toml", "--out", "{tmp}/d"], "not UTF-8 text (UTF-16"),
    (["design", "{tmp}/binary.toml", "--out", "{tmp}/d"], "not UTF-8 text (binary"),
    (["table", "{tmp}/broken.json"], "not a results.json"),
    (["table", "{tmp}/list.json"], "no 'manoeuvres' table of laws"),
]

# recipes changed from synthesis/f16_mrc_hinf.toml: (old text, new text, expected fragment); each must fail
# in about a second, before the polytope and the LMIs
RECIPE_CASES = [
    ('outputs = ["V", "h"]', 'outputs = ["V", "zz"]', "field 'reference.outputs': ['zz'] are not states"),
    ('solver = "TSDESIGN-IPM"', 'solver = "NOPE"', "field 'lmi.solver': solver 'NOPE' is not an SDP solver"),
    ("initial = { V_m_s = 130.0", "initial = { V_m_s = 5.0", "field 'simulation.initial' (V 5.0 m/s"),
    ("initial = { V_m_s = 130.0", "initial = { V_m_s = 200.0", "outside the polytope domain"),
    ("A_m = [[-0.2, 0.0], [0.0, -0.2]]", "A_m = [[0.2, 0.0], [0.0, -0.2]]", "field 'reference.A_m' must be Hurwitz"),
    ('options = { engine = "static" }', 'options = { enigne = "static" }', "unknown model option(s) ['enigne']"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { limits = { rudder_deg = 10 }, "
     "initial_box = { V_m_s = 5 } }", "'rudder' is not an input of the design model"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { limits = { elevator_deg = 10 }, "
     "initial_box = { alpha_m = 5 } }", "'alpha' is in rad, the suffix says m"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { limits = { elevator = 10 }, "
     "initial_box = { V_m_s = 5 } }", "field 'lmi.input_bounds.limits.elevator' must end in a unit"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { limits = { elevator_deg = 0 }, "
     "initial_box = { V_m_s = 5 } }", "lmi.input_bounds.limits.elevator_deg"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { rates = { elevator_deg = 10 }, "
     "initial_box = { V_m_s = 5 } }", "field 'lmi.input_bounds.rates.elevator_deg' must be a rate"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { rates = { rudder_deg_s = 10 }, "
     "initial_box = { V_m_s = 5 } }", "'rudder' is not an input of the design model"),
    ("effort_weight = 10.0", "effort_weight = 10.0\ninput_bounds = { limits = { elevator_deg = 10 }, "
     "initial_box = { V_m_s = 5 }, level = 0 }", "field 'lmi.input_bounds.level'"),
    ("grid = 11 ", "grid = 400 ", "field 'polytope.grid' = 400: the TP transformation's 2.56e+10 grid points"),
    ("t_final_s = 100.0", "t_final_s = 1e9", "field 'manoeuvres[0].t_final_s' = 1000000000.0"),
    ("initial = { V_m_s = 130.0", "initial = { V_kt = 250.0", "field 'V_kt' must end in a unit"),
    ("initial = { V_m_s = 130.0", "initial = { V_m_s = 130.0, V_ft_s = 400.0", "field 'V' is given twice"),
    ("initial = { V_m_s = 130.0", "initial = { V_m_s = 130.0, W_m_s = 1.0", "unknown field"),
]


@pytest.mark.parametrize("argv, fragment", CASES, ids=[" ".join(c[0][:2]) + f" #{k}" for k, c in enumerate(CASES)])
def test_bad_input_is_one_line_and_exit_2(argv, fragment, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    (tmp_path / "utf16.toml").write_bytes("[recipe]\nname = 'x'\n".encode("utf-16"))
    (tmp_path / "binary.toml").write_bytes(bytes(range(128, 256)))
    (tmp_path / "broken.json").write_text('{"manoeuvres": {')
    (tmp_path / "list.json").write_text('["manoeuvres"]')
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    cap = capsys.readouterr()
    assert fragment in cap.err, cap.err
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


@pytest.mark.parametrize("old, new, fragment", RECIPE_CASES, ids=[c[2][:40] for c in RECIPE_CASES])
def test_bad_recipes_fail_early_with_one_line(old, new, fragment, tmp_path, capsys):
    import time

    from tsdesign._paths import resolve_data_file

    text = resolve_data_file("f16_mrc_hinf", "synthesis").read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new))
    t0 = time.perf_counter()
    assert main(["design", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert time.perf_counter() - t0 < 20.0  # before the polytope and the LMI solve
    cap = capsys.readouterr()
    assert fragment in cap.err, cap.err
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert not (tmp_path / "out").exists()


def _tiny_controller_folder(folder):
    """A valid controller folder of a 2-state toy design (not an F-16 one)."""
    from test_lmi import random_lti_aug

    from tsdesign.lmi import synthesize

    aug = random_lti_aug(0, n=2, m=2)
    synthesize(aug, condition="lti").save(folder / "controller")
    aug.ts_model.save(folder / "ts_model")
    return folder


def _damage(folder, what):
    import numpy as np

    if what == "truncated npz":
        p = folder / "controller.npz"
        p.write_bytes(p.read_bytes()[:100])
    elif what == "random npz":
        (folder / "controller.npz").write_bytes(bytes(range(256)) * 4)
    elif what == "pickled npz":
        np.savez(folder / "controller.npz", K=np.array([{"a": 1}], dtype=object))
    elif what == "truncated json":
        p = folder / "controller.json"
        p.write_text(p.read_text()[:200])
    elif what == "json without gamma":
        import json

        p = folder / "controller.json"
        meta = json.loads(p.read_text())
        del meta["gamma"]
        p.write_text(json.dumps(meta))
    elif what == "truncated ts_model":
        p = folder / "ts_model.npz"
        p.write_bytes(p.read_bytes()[:50])
    elif what == "weights times 3":  # no longer a convex blend of the vertices: refused, not flown
        from tsdesign.polytope import GridWeights, TSModel

        ts = TSModel.load(folder / "ts_model")
        two = TSModel(np.stack([ts.A[0]] * 2), np.stack([ts.B[0]] * 2),
                      [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], ts.state_names, ts.input_names,
                      premise_states=("x1",))
        two.save(folder / "ts_model")
        p = folder / "ts_model.npz"
        arr = dict(np.load(p))
        arr["mode0_values"] = 3.0 * arr["mode0_values"]
        np.savez_compressed(p, **arr)
    elif what != "another plant":
        raise AssertionError(what)


DAMAGED = [("truncated npz", "controller.npz: damaged or truncated"), ("random npz", "controller.npz: damaged"),
           ("pickled npz", "holds Python objects, which are never loaded"),
           ("truncated json", "controller.json: damaged or not JSON"),
           ("json without gamma", "controller.json: field 'gamma' is missing"),
           ("truncated ts_model", "ts_model.npz: damaged or truncated"),
           ("weights times 3", "they must be non-negative and sum to 1"),
           ("another plant", "is not a model of the recipe's plant 'f16'")]


@pytest.mark.parametrize("what, fragment", DAMAGED, ids=[d[0] for d in DAMAGED])
def test_damaged_controller_folders_name_the_file(what, fragment, tmp_path, capsys):
    folder = _tiny_controller_folder(tmp_path)
    _damage(folder, what)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["simulate", "f16_gs_vs_pdc", str(folder)]) == 2
    cap = capsys.readouterr()
    assert fragment in cap.err, cap.err
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err and "allow_pickle" not in cap.err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("what, fragment", [("zero quaternion", "quaternion norm = 0"),
                                            ("u = 1e6 m/s", "airspeed |(u, v, w)|")])
def test_simulate_refuses_initial_states_the_model_cannot_start_from(what, fragment):
    """From Python: a zero quaternion (it simulated to NaN, reported as 'ground
    contact (clearance nan m)') and an airspeed of 1e6 m/s are refused up front."""
    import math

    import tsdesign
    from tsdesign.errors import OutOfValidityDomain

    plant = tsdesign.load_aircraft("a310").model(attitude="quaternion")
    trim = plant.trim(flight_path_angle_rad=math.radians(-3.0), gear_height_m=500.0)
    x0 = trim.x.copy()
    if what == "zero quaternion":
        x0[6:10] = 0.0
    else:
        x0[0] = 1e6
    import re

    with pytest.raises(OutOfValidityDomain, match=re.escape(fragment)):
        tsdesign.simulate(plant, x0, 1.0, dt=0.05, inputs=trim.u)


def test_every_cli_argument_has_help():
    from tsdesign.cli import _parser

    parser = _parser()
    subs = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    missing = [f"{name} {a.dest}" for name, sub in subs.choices.items() for a in sub._actions
               if a.dest != "help" and not a.help]
    missing += [a.dest for a in parser._actions if a.dest not in ("help", "command") and not a.help
                and a is not subs]
    assert missing == []


def _api_case(what):
    """One bad call of the Python API (what a script might pass)."""
    import numpy as np

    from tsdesign.lmi import ReferenceModel, model_reference, synthesize
    from tsdesign.polytope import GridWeights, TSModel

    A, B = -np.eye(2)[None].repeat(2, 0), np.ones((2, 2, 1))
    w = [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))]
    names = dict(state_names=("x1", "x2"), input_names=("u",), premise_states=("x1",))
    if what == "NaN vertex":
        A = A.copy()
        A[1, 0, 1] = np.nan
        TSModel(A, B, w, **names)
    elif what == "weights times 3":
        TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), 3 * np.eye(2))], **names)
    elif what == "negative weight":
        TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.array([[1.2, -0.2], [0.0, 1.0]]))], **names)
    elif what == "C of the wrong shape":
        TSModel(A, B, w, C=np.ones((2, 1, 3)), **names)
    elif what == "NaN grid":
        GridWeights("x1", np.array([-1.0, np.nan]), np.eye(2))
    elif what == "synthesize(None)":
        synthesize(None, condition="T1-Q")
    elif what == "NaN augmented system":
        ts = TSModel(A, B, w, **names)
        aug = model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["x1"])
        aug.A[0, 0, 0] = np.nan
        synthesize(aug, condition="quadratic")
    else:
        raise AssertionError(what)


API_CASES = [("NaN vertex", "A of vertex 1 has a non-finite entry"),
             ("weights times 3", "must be non-negative and sum to 1"),
             ("negative weight", "must be non-negative and sum to 1"),
             ("C of the wrong shape", "C must have shape (2, n_y, 2)"),
             ("NaN grid", "grid and values must be finite"),
             ("synthesize(None)", "aug must be the augmented system"),
             ("NaN augmented system", "the augmented system's A have non-finite entries")]


@pytest.mark.parametrize("what, fragment", API_CASES, ids=[c[0] for c in API_CASES])
def test_bad_python_api_input_is_refused_with_its_name(what, fragment):
    """The API refuses what it cannot use, naming it (an InvalidInput), instead of a numpy or
    cvxpy error downstream or a result built on it."""
    from tsdesign.errors import InvalidInput

    with pytest.raises(InvalidInput) as exc:
        _api_case(what)
    assert fragment in str(exc.value)


@pytest.mark.parametrize("old, new, fragment", [
    ("aim_point_m = 300.0", "aim_point_m = 1e9", "field 'landing.aim_point_m'"),
    ("flare_height_m = 24.0", "flare_height_m = 400.0", "landing.flare_height_m"),
    ("start_gear_height_m = 300.0", "start_gear_height_m = 20.0", "must be below 'landing.start_gear_height_m'"),
])
def test_landing_settings_outside_an_approach_are_refused_at_load(old, new, fragment, tmp_path):
    """[landing] values no approach to the runway can use fail at load, naming the field (an aiming
    point 1e9 m past the threshold had flown 31 s of overflow warnings into a turbulence error)."""
    from tsdesign.errors import ModelDefinitionError
    from tsdesign.recipe import load_recipe

    text = load_recipe("a310_autoland").path.read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new))
    with pytest.raises(ModelDefinitionError, match=fragment.replace("(", r"\(").replace(".", r"\.")):
        load_recipe(bad)
