"""Aircraft files: resolution, SI conversion, overrides and malformed input."""

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import tsdesign
from tsdesign import ModelDefinitionError
from tsdesign._paths import data_dir

A310_TOML = data_dir("models") / "a310.toml"


def _write_variant(tmp_path: Path, edit) -> Path:
    text = A310_TOML.read_text()
    new = edit(text)
    assert new != text, "the edit did not change the file"
    path = tmp_path / "variant.toml"
    path.write_text(new)
    return path


def test_name_and_path_resolve_to_the_same_aircraft():
    a = tsdesign.load_aircraft("a310")
    b = tsdesign.load_aircraft(A310_TOML)
    assert a.params == b.params
    assert a.source.resolve() == A310_TOML.resolve()


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ModelDefinitionError, match=r"no models entry named 'b747'.*a310"):
        tsdesign.load_aircraft("b747")


def test_si_conversion_of_table_14_and_15(a310):
    P = a310.params
    assert P.mass_kg == 150000.0
    assert (P.Ixx_kg_m2, P.Iyy_kg_m2, P.Izz_kg_m2, P.Ixz_kg_m2) == (1e7, 1.6e7, 2.4e7, -1e6)
    assert P.engine_offset_z_m == pytest.approx(2.0, abs=1e-3)  # 0.2667 c-bar
    assert P.aero_center_x_m == pytest.approx(0.0, abs=1e-12)  # XCG = 21 %
    assert P.gear_x_m == pytest.approx(-3.45) and P.gear_z_m == pytest.approx(5.775)
    specs = {s.name: s for s in P.actuators.specs}
    assert specs["de"].rate_limit == pytest.approx(math.radians(20.0))
    assert specs["da"].upper == pytest.approx(math.radians(55.0))
    assert (specs["epr"].lower, specs["epr"].upper, specs["epr"].rate_limit) == (0.95, 1.6, 0.1)
    assert P.fuzzy_bounds["alpha"] == pytest.approx((-math.pi / 2, math.pi / 2))
    assert P.fuzzy_bounds["Va"] == (1.0, 500.0)


def test_density_from_the_calc_formula_and_its_override():
    # rho = 353 / T at sea level, T0 = 15 + 273 K: the toolbox's 1.2257 kg/m^3
    a = tsdesign.load_aircraft("a310")
    assert a.params.density_kg_m3 == pytest.approx(353.0 / 288.0, rel=1e-15)
    assert round(a.params.density_kg_m3, 4) == 1.2257
    hot = tsdesign.load_aircraft("a310", overrides={"atmosphere.runway_elevation_m": 1000.0})
    t0, t = 288.0, 288.0 - 6.5
    assert hot.params.density_kg_m3 == pytest.approx(353.0 / t * (t / t0) ** 5.25, rel=1e-14)
    fixed = tsdesign.load_aircraft("a310", overrides={"atmosphere.density_kg_m3": 1.1})
    assert fixed.params.density_kg_m3 == 1.1


def test_mass_override_moves_the_inertia_and_the_approach_speed():
    a = tsdesign.load_aircraft("a310", overrides={"mass.mass_kg": 120000.0})
    dm = 120000.0 - 150000.0
    assert a.params.Ixx_kg_m2 == pytest.approx(1e7 + 45 * dm)
    assert a.params.Iyy_kg_m2 == pytest.approx(1.6e7 + 33 * dm)
    assert a.params.Izz_kg_m2 == pytest.approx(2.4e7 + 100 * dm)
    # Vc = 2.572 + 0.5144 max(119 sqrt(120/140), 118) = 2.572 + 0.5144 * 118
    assert a.params.approach_calibrated_airspeed_m_s == pytest.approx(2.572 + 0.5144 * 118.0)
    b = tsdesign.load_aircraft("a310")
    assert b.params.approach_calibrated_airspeed_m_s == pytest.approx(65.934, abs=5e-4)  # docs/a310_benchmark.md


@pytest.mark.parametrize(
    "overrides, pattern",
    [
        ({"mass.mass_kg": -1.0}, r"'mass\.mass_kg' must be in \(0, 1e\+07\], got -1"),
        ({"mass.mass_kg": "heavy"}, r"'mass\.mass_kg' must be a number, got 'heavy'"),
        ({"inertia.Ixz_ref_kg_m2": 3e7}, r"not positive definite"),
        ({"inertia.Izz_ref_kg_m2": 4e7}, r"triangle inequality"),
        ({"geometry.wing_area_m2": 0.0}, r"'geometry\.wing_area_m2' must be in \(0"),
        ({"mass.mass_lb": 3.0}, r"unknown field\(s\) 'mass\.mass_lb'"),
        ({"actuators.de.lower_deg": 30.0}, r"actuator 'de' needs lower < upper"),
        ({"fuzzy_bounds.Va_m_s": [0.0, 500.0]}, r"Va_m_s' needs a lower bound > 0"),
        ({"fuzzy_bounds.alpha_deg": [10.0, -10.0]}, r"alpha_deg' must have lower < upper"),
        ({"fuzzy_bounds.beta_deg": [-100.0, 90.0]}, r"beta_deg' must be in \[-90, 90\], got -100"),
        ({"aircraft.plant": "zeppelin"}, r"'aircraft\.plant' must be one of"),
        ({"nosuch.key": 1}, r"there is no table 'nosuch'"),
        ({"atmosphere.density_kg_m3": -1.0}, r"density_kg_m3' must be in \(0, 2\], got -1"),
    ],
)
def test_overrides_are_validated_like_the_file(overrides, pattern):
    with pytest.raises(ModelDefinitionError, match=pattern):
        tsdesign.load_aircraft("a310", overrides=overrides)


def test_missing_field_is_named(tmp_path):
    path = _write_variant(tmp_path, lambda t: re.sub(r"\nCm_q = .*\n", "\n", t))
    with pytest.raises(ModelDefinitionError, match=r"field 'aerodynamics\.Cm_q' is missing"):
        tsdesign.load_aircraft(path)


def test_missing_table_is_named(tmp_path):
    def drop_engine(t):
        start = t.index("[engine]")
        end = t.index("[atmosphere]")
        return t[:start] + t[end:]

    path = _write_variant(tmp_path, drop_engine)
    with pytest.raises(ModelDefinitionError, match=r"field 'engine' is missing \(expected a table\)"):
        tsdesign.load_aircraft(path)


def test_not_toml_is_reported(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[mass\nmass_kg = 3")
    with pytest.raises(ModelDefinitionError, match="not valid TOML"):
        tsdesign.load_aircraft(path)


def test_every_dimensional_field_has_a_unit_or_is_a_coefficient():
    doc = tomllib.loads(A310_TOML.read_text())
    dimensionless = {"aerodynamics", "fuzzy_bounds", "aircraft"}
    units = ("_kg", "_m2", "_m", "_mac", "_percent", "_N", "_K", "_degC", "_m_s", "_m_s2", "_kg_m3",
             "_kt", "_t", "_s", "_deg", "_deg_s", "_per_s", "_kg_m2", "_per_m", "_rad_m")
    allowed_plain = {"lower", "upper", "limits_relative_to_trim", "Vaz_over_Vax", "Vay_over_Va", "basis"}

    def walk(table, path):
        for k, v in table.items():
            if isinstance(v, dict):
                yield from walk(v, path + [k])
            elif path and path[0] not in dimensionless:
                yield ".".join(path + [k])

    missing = [k for k in walk(doc, []) if not k.split(".")[-1].endswith(units)
               and k.split(".")[-1] not in allowed_plain]
    assert missing == []


def test_wheel_layout_is_found_first(tmp_path, monkeypatch):
    import tsdesign._paths as paths

    fake_pkg = tmp_path / "tsdesign"
    (fake_pkg / "_data" / "models").mkdir(parents=True)
    monkeypatch.setattr(paths, "_PACKAGE", fake_pkg)
    assert paths.data_dir("models") == fake_pkg / "_data" / "models"


# --- plants named by module path: plant = "package.module:Name" ------------------------------

SPRING_MODULE = '''
import numpy as np
from tsdesign.aircraft.base import NonlinearModel, Trim
from tsdesign.layout import Layout


class Spring(NonlinearModel):
    """x' = v, v' = -k x**3 - c v + b u (a hardening spring)."""
    state_layout = Layout(("x", "v"), ("m", "m/s"))
    input_layout = Layout(("force",), ("N",))

    def __init__(self, params, *, hardening=True):
        self.k, self.c, self.b = params["k"], params["c"], params["b"]
        self.power = 3 if hardening else 1

    def derivatives(self, t, x, u, wind=None):
        return np.stack([x[..., 1], -self.k * x[..., 0] ** self.power - self.c * x[..., 1] + self.b * u[..., 0]], -1)

    def trim(self):
        return Trim(np.zeros(2), np.zeros(1), 0.0, self.state_names, self.input_names, {})


def not_a_model(params):
    return "a string"

NOT_CALLABLE = 3
'''

SPRING_FILE = """[aircraft]
name = "spring rig"
plant = "{plant}"

[parameters]
k = 2.0
c = 0.5
b = 4.0
"""


@pytest.fixture
def spring_module(tmp_path, monkeypatch):
    (tmp_path / "spring_plant.py").write_text(SPRING_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))

    def write(plant: str = "spring_plant:Spring", text: str = SPRING_FILE) -> Path:
        path = tmp_path / "spring.toml"
        path.write_text(text.format(plant=plant))
        return path

    return write


def test_a_plant_named_by_module_path_is_built_with_its_parameters_and_options(spring_module):
    """Without a parser of its own the file's [parameters] reach the class as a dict; the class's
    keyword options are the model's options (an unknown one refused); the Aircraft pickles (a
    campaign's workers rebuild the plant by its module path) and the derivatives are the file's."""
    import pickle

    aircraft = tsdesign.load_aircraft(spring_module())
    assert aircraft.params == {"k": 2.0, "c": 0.5, "b": 4.0}
    x, u = np.array([0.3, -0.2]), np.array([0.1])
    expected = np.array([-0.2, -2.0 * 0.3**3 - 0.5 * -0.2 + 4.0 * 0.1])
    np.testing.assert_allclose(aircraft.model().derivatives(0.0, x, u), expected, rtol=1e-15)
    linear = pickle.loads(pickle.dumps(aircraft)).model(hardening=False)
    np.testing.assert_allclose(linear.derivatives(0.0, x, u)[1], -2.0 * 0.3 - 0.5 * -0.2 + 0.4, rtol=1e-15)
    with pytest.raises(ModelDefinitionError, match="hardening"):
        aircraft.model(stiff=True)
    with pytest.raises(ModelDefinitionError, match="has no channel 'lateral'"):
        aircraft.channel("lateral")


@pytest.mark.parametrize("plant, pattern", [
    ("spring_plant", r"field 'aircraft.plant' must be one of .* or 'package.module:Name', got 'spring_plant'"),
    ("spring_plant:", r"'spring_plant:' must be 'package.module:Name'"),
    ("no_such_module_xyz:Spring", r"cannot import module 'no_such_module_xyz'"),
    ("spring_plant:Sprung", r"module 'spring_plant' has no 'Sprung'"),
    ("spring_plant:NOT_CALLABLE", r"is not callable"),
])
def test_a_bad_module_path_is_named_when_the_file_is_read(spring_module, plant, pattern):
    with pytest.raises(ModelDefinitionError, match=pattern):
        tsdesign.load_aircraft(spring_module(plant))


def test_a_module_plant_that_builds_no_model_or_has_a_bad_parameter_is_named(spring_module):
    with pytest.raises(ModelDefinitionError, match="returned str, not a NonlinearModel"):
        tsdesign.load_aircraft(spring_module("spring_plant:not_a_model")).model()
    with pytest.raises(ModelDefinitionError, match=r"parameters\.k"):
        tsdesign.load_aircraft(spring_module(text=SPRING_FILE.replace("k = 2.0", 'k = "two"')))


def test_a_model_name_is_not_shadowed_by_a_folder_of_that_name_in_the_working_folder(tmp_path, monkeypatch):
    """`aircraft = "f16"` in a recipe, run from a folder holding an output folder named f16."""
    (tmp_path / "f16").mkdir()
    monkeypatch.chdir(tmp_path)
    assert tsdesign.load_aircraft("f16").name == tsdesign.load_aircraft(data_dir("models") / "f16.toml").name


def test_the_sensors_table_is_read_in_si_and_checked(tmp_path):
    """[sensors]: each measured state's error converted to SI with its basis kept; a unit outside
    the list and a missing basis are named."""
    a = tsdesign.load_aircraft("a310")
    s = a.params.sensors
    assert s["alpha"] == (pytest.approx(math.radians(0.25), rel=1e-15), "angle-of-attack vane, 0.25 deg")
    assert s["h"][0] == 0.84 and s["y"][0] == 1.75 and s["q"][0] == pytest.approx(math.radians(0.05))
    assert s["h"][2] == 0.5 and len(s["q"]) == 2  # the ILS noise's correlation time; none for the IRS
    f16 = tsdesign.load_aircraft("f16").params.sensors
    assert set(f16) == {"V", "alpha", "q", "theta", "h"} and "barometric" in f16["h"][1]
    bad = _write_variant(tmp_path, lambda t: t.replace('h = { sigma_m = 0.84', 'h = { sigma_ft = 0.84'))
    with pytest.raises(ModelDefinitionError, match=r"table 'sensors.h' needs one error field"):
        tsdesign.load_aircraft(bad)
    bad = _write_variant(tmp_path, lambda t: t.replace(', basis = "IRS heading, 0.05 deg"', ""))
    with pytest.raises(ModelDefinitionError, match=r"sensors.psi.basis"):
        tsdesign.load_aircraft(bad)


def test_a_loaded_documents_copy_is_deepcopys_and_its_own():
    """load_toml's copy (tree_copy) equals copy.deepcopy of the parse, shares no table or array with
    it, and an override applied to one run's document does not reach the next run's."""
    import copy

    from tsdesign.aircraft.reader import apply_overrides, load_toml, tree_copy

    path = A310_TOML
    a, b = load_toml(path), load_toml(path)
    assert a == b == copy.deepcopy(a) == tree_copy(a)

    def tables(d):
        yield d
        for v in (d.values() if isinstance(d, dict) else d if isinstance(d, list) else ()):
            if isinstance(v, (dict, list)):
                yield from tables(v)

    assert not {id(t) for t in tables(a)} & {id(t) for t in tables(b)}
    mass = a["mass"]["mass_kg"]
    c = apply_overrides(a, {"mass.mass_kg": mass + 1.0})
    assert c["mass"]["mass_kg"] == mass + 1.0 and a["mass"]["mass_kg"] == mass
    assert load_toml(path)["mass"]["mass_kg"] == mass
