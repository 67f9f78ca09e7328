"""Walker specs: loading by name or path, parameter validation, pickling, rebuilding a basin's model
on a worker, the keys for coordinates' meaning, the analyses' slopes and checks across parameters,
and errors that name the file, the line and the key."""

import pickle

import numpy as np
import pytest

import bipedlab.passive.analysis.basins as B
from bipedlab.errors import BipedlabError, ParameterError
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.models import SpecError, WalkerModel, load_model, parse_spec
from bipedlab.passive.models.spec import shipped_spec

COMPASS = shipped_spec("compass").read_text()
KNEED = shipped_spec("kneed").read_text()


def _line_of(text, needle, start=0):
    """1-based line of the first line containing ``needle`` at or after line index ``start``."""
    lines = text.splitlines()
    return next(k + 1 for k in range(start, len(lines)) if needle in lines[k])


def test_a_spec_file_loads_by_path_with_parameter_overrides(tmp_path):
    path = tmp_path / "my_walker.toml"
    path.write_text(COMPASS.replace('name = "compass"', 'name = "my_walker"'))
    m = load_model(str(path), {"m_h": "12.5", "a": 0.4})
    assert m.name == "my_walker" and m.params.m_h == 12.5 and m.params.a == 0.4
    assert load_model(str(path), m_h=12.5, a=0.4) == m and type(m) is WalkerModel
    assert m.with_params(a=0.5) == load_model(str(path), {"m_h": 12.5})
    r = step_map(m, np.array([-0.2, 0.2, 1.1, 0.4]), 0.05, backend="scipy")
    assert not r.fell and r.time > 0.3
    # pickled as plain data: its spec's text and the values, parsed again where it is unpickled
    name, args = m.__reduce__()
    assert name is WalkerModel and args[0].text == path.read_text() and args[1]["m_h"] == 12.5
    again = pickle.loads(pickle.dumps(m))
    assert again == m and again.params.a == 0.4
    path.unlink()  # the file is not needed to rebuild the walker
    assert pickle.loads(pickle.dumps(m)) == m
    # a basin's worker rebuilds it from the spec's text, and a changed spec is another basin
    spec = B.make_spec(m, 0.05, np.array([-0.2, 0.2, 1.1, 0.4]), plane="dth1,dth2", grid=(1, 1))
    assert spec.model() == m
    other = load_model("compass", m_h=12.5, a=0.4)
    assert B.make_spec(other, 0.05, spec.x_star, plane="dth1,dth2", grid=(1, 1)).key() != spec.key()


def test_parameters_are_validated_against_their_declared_ranges():
    with pytest.raises(
        ParameterError, match=r"invalid m = -1.0: expected 0.0 < value <= 10000.0 kg"
    ):
        load_model("compass", {"m": -1.0})
    with pytest.raises(ParameterError, match=r"invalid spokes = 2.0: expected 5.0 <= value"):
        load_model("rimless", {"spokes": 2.0})
    with pytest.raises(ParameterError, match="a parameter of the compass model: a, b, g, m, m_h"):
        load_model("compass", {"mass": 1.0})
    with pytest.raises(ParameterError, match="a parameter of the compass model"):
        load_model("compass").with_params(mass=1.0)
    with pytest.raises(ParameterError, match=r"invalid g = 'fast': expected 0.0 < value <= 100.0"):
        load_model("torso", {"g": "fast"})
    with pytest.raises(ParameterError, match=r"model.*or a walker spec file"):
        load_model("quadruped", {})


@pytest.mark.parametrize(
    "edit,key,needle",
    [
        # an unknown name in an expression: the line of that key
        (('angle = "th2 + pi"', 'angle = "th3 + pi"'), "links[1].angle", 'angle = "th3 + pi"'),
        # a bad range
        (('range = "(0, 10]" }\nb', 'range = "(0, ten]" }\nb'), "parameters.a.range", "a = {"),
        # a default outside its own range
        (("default = 9.81", "default = -9.81"), "parameters.g.default", "g = {"),
        # an unknown point
        (('from = "hip"', 'from = "knee"'), "links[1].from", 'from = "knee"'),
        # a guard direction
        (
            ('guard = "th1 - th2"\ndirection = "+"', 'guard = "th1 - th2"\ndirection = "sideways"'),
            "phases[0].direction",
            'direction = "sideways"',
        ),
        # a jump on a phase that is not the last one
        (
            ('guard = "th1 - th2"', 'guard = "th1 - th2"\nimpact = "plastic"'),
            "phases[0].impact",
            'impact = "plastic"',
        ),
        # a relabelling that is not affine
        (
            ('th1 = "th2", th2 = "th1"', 'th1 = "sin(th2)", th2 = "th1"'),
            "impact.relabel.th1",
            "relabel =",
        ),
        # a section that is not linear
        (
            ('equation = "th1 + th2 = 2*slope"', 'equation = "th1*th2 = 2*slope"'),
            "section.equation",
            'equation = "th1*th2',
        ),
        # an unknown key
        (('com = "a"', 'com = "a"\ncolour = "red"'), "links[0].colour", "colour ="),
    ],
)
def test_errors_name_the_line_and_the_key(edit, key, needle):
    old, new = edit
    assert old in COMPASS
    text = COMPASS.replace(old, new, 1)
    with pytest.raises(SpecError) as info:
        parse_spec(text, "walker.toml")
    err = info.value
    assert isinstance(err, BipedlabError) and err.key == key, str(err)
    assert err.line == _line_of(text, needle), str(err)
    assert str(err).startswith(f"walker.toml:{err.line}: {key}: ")


def test_toml_syntax_errors_name_the_line():
    text = COMPASS.replace('length = "l"', 'length = = "l"', 1)
    with pytest.raises(
        SpecError, match=rf"walker.toml:{_line_of(text, 'length = =')}: not valid TOML"
    ):
        parse_spec(text, "walker.toml")


def test_a_missing_section_is_named():
    text = COMPASS.replace("[section]\nequation", "[sections]\nequation")
    with pytest.raises(SpecError, match=r"sections: unknown key"):
        parse_spec(text, "w.toml")
    with pytest.raises(SpecError, match=r"w.toml: section: missing"):
        parse_spec(COMPASS.replace('[section]\nequation = "th1 + th2 = 2*slope"\n', ""), "w.toml")


def test_expressions_are_arithmetic_only():
    text = COMPASS.replace('mass = "m_h"', "mass = \"__import__('os')\"")
    with pytest.raises(SpecError, match=r"masses\[0\].mass: .* is not an expression"):
        parse_spec(text, "w.toml")


def test_coordinates_say_what_they_are():
    m = load_model("compass")
    rows = m.describe()["coordinates"]
    assert [r["name"] for r in rows] == ["th1", "th2"]
    assert rows[0]["doc"].startswith("stance leg from the vertical")
    lo = COMPASS.index("coordinates = [")
    hi = COMPASS.index("]\n", lo) + 2
    plain = parse_spec(COMPASS[:lo] + 'coordinates = ["th1", "th2"]\n' + COMPASS[hi:], "plain.toml")
    assert plain.coordinate_names == ("th1", "th2") and plain.coordinate_docs == ("", "")


def test_the_analyses_default_slopes_are_spec_data():
    assert load_model("compass").spec.cascade_slopes == (0.06, 0.095, 0.0002)
    assert load_model("torso").spec.family_slopes is None  # the library's default
    assert load_model("torso").spec.basin_plane == ("th3", "dth3")  # the torso
    assert load_model("compass").spec.basin_plane == ("th1", "dth1")  # the default
    text = COMPASS.replace("time_limit = 5.0\n", "time_limit = 5.0\nfamily_slopes = [0.01, 0.2]\n")
    assert parse_spec(text, "w.toml").family_slopes == (0.01, 0.2)


def _compass_with(old, new):
    assert old in COMPASS
    return COMPASS.replace(old, new, 1)


@pytest.mark.parametrize(
    "text,key,needle",
    [
        # a family range that misses the reference slope (3 degrees)
        (
            _compass_with("time_limit = 5.0\n", "time_limit = 5.0\nfamily_slopes = [0.06, 0.2]\n"),
            "model.family_slopes",
            "family_slopes =",
        ),
        # a cascade grid beyond the slope range
        (
            _compass_with("[0.06, 0.095, 0.0002]", "[0.06, 0.5, 0.0002]"),
            "model.cascade_slopes",
            "cascade_slopes =",
        ),
        # a coordinate table with an unknown key
        (
            _compass_with('{ name = "th2", doc', '{ name = "th2", colour = "red", doc'),
            "model.coordinates[1].colour",
            'name = "th2", colour',
        ),
        # a check over a name that is not a parameter
        (
            _compass_with("[constants]", '[[checks]]\ncondition = "a + c > 0"\n\n[constants]'),
            "checks[0].condition",
            'condition = "a + c',
        ),
        # a check the defaults do not satisfy
        (
            _compass_with("[constants]", '[[checks]]\ncondition = "a > b"\n\n[constants]'),
            "checks[0].condition",
            'condition = "a > b"',
        ),
        # a check naming a parameter it does not use
        (
            _compass_with(
                "[constants]", '[[checks]]\ncondition = "a + b > 0"\nparameter = "m"\n\n[constants]'
            ),
            "checks[0].parameter",
            'parameter = "m"',
        ),
        # a basin plane of one state twice
        (
            _compass_with("time_limit = 5.0\n", 'time_limit = 5.0\nbasin_plane = ["th1", "th1"]\n'),
            "model.basin_plane",
            "basin_plane =",
        ),
        # a parameter named like a method of the parameter vector
        (_compass_with("\nb = {", "\nreplace = {"), "parameters.replace", "replace = {"),
    ],
)
def test_new_keys_errors_name_the_line_and_the_key(text, key, needle):
    with pytest.raises(SpecError) as info:
        parse_spec(text, "walker.toml")
    err = info.value
    assert err.key == key, str(err)
    assert err.line == _line_of(text, needle), str(err)


def test_checks_across_parameters_name_their_parameter():
    text = _compass_with(
        "[constants]",
        '[[checks]]\ncondition = "a + b <= 2"\ndoc = "a leg of at most 2 m"\n\n[constants]',
    )
    spec = parse_spec(text, "w.toml")
    assert WalkerModel(spec, {"a": 1.0, "b": 1.0}).params.b == 1.0  # on the bound: <= holds
    with pytest.raises(ParameterError, match=r"invalid b = 1.5: expected a leg of at most 2 m"):
        WalkerModel(spec, {"a": 1.0, "b": 1.5})


def _line(text, needle):
    return next(k + 1 for k, line in enumerate(text.splitlines()) if needle in line)


@pytest.mark.parametrize(
    "old,new,key,needle",
    [
        # a lock angle that is not linear in the coordinates
        ('angle = "th3 - th2"', 'angle = "sin(th3 - th2)"', "locks[0].angle", "sin(th3"),
        # an impact naming no declared lock
        (
            'impact = { lock = "knee" }',
            'impact = { lock = "ankle" }',
            "phases[0].impact.lock",
            "ankle",
        ),
        # a lock impact on heel strike (the last phase)
        (
            'impact = "plastic"',
            'impact = { lock = "knee" }',
            "phases[1].impact",
            'direction = "+"\nimpact',
        ),
        # a lock no phase engages
        ('impact = { lock = "knee" }\n', "", "locks[0].name", 'name = "knee"'),
        # start_fall on a phase the step never starts in
        (
            'impact = "plastic"',
            'impact = "plastic"\nstart_fall = "late"',
            "phases[1].start_fall",
            'start_fall = "late"',
        ),
        # the second fall of the second phase: its own line
        (
            'guard = "th1 + th2 - 2*slope", direction = "-"',
            'guard = "th1 + th2 - 2*slope", direction = "down-ish"',
            "phases[1].falls[1].direction",
            '"down-ish"',
        ),
        # an unknown key in a phase's fall
        (
            '{ name = "scuff_locked_knee", guard = "th1 - th2", direction = "+" }',
            '{ name = "scuff_locked_knee", guard = "th1 - th2", direction = "+", colour = 1 }',
            "phases[1].falls[0].colour",
            "colour = 1",
        ),
        # a tied seed in the section equation
        ("th1 = [-0.30, -0.10]", 'th1 = "th3"', "gaits.seeds.th1", 'th1 = "th3"'),
    ],
)
def test_lock_keys_errors_name_the_line_and_the_key(old, new, key, needle):
    assert old in KNEED
    text = KNEED.replace(old, new, 1)
    with pytest.raises(SpecError) as info:
        parse_spec(text, "kneed.toml")
    err = info.value
    assert err.key == key, str(err)
    if "\n" in needle:  # the line of needle's last part, after its first
        first, last = needle.split("\n")
        lines = text.splitlines()
        k = next(i for i in range(len(lines) - 1) if first in lines[i] and last in lines[i + 1])
        assert err.line == k + 2, str(err)
    else:
        assert err.line == _line(text, needle), str(err)
