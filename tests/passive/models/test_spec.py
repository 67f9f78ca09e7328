"""Walker specs: loading by name or path, parameter validation, pickling, rebuilding a basin's model
on a worker, and errors that name the file, the line and the key."""

import importlib
import pickle

import numpy as np
import pytest

import bipedlab.passive.analysis.basins as B
from bipedlab.errors import BipedlabError, ParameterError
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.models import SpecError, get_model, load_model, parse_spec
from bipedlab.passive.models.spec import shipped_spec

COMPASS = shipped_spec("compass").read_text()


def _line_of(text, needle, start=0):
    """1-based line of the first line containing ``needle`` at or after line index ``start``."""
    lines = text.splitlines()
    return next(k + 1 for k in range(start, len(lines)) if needle in lines[k])


def test_a_spec_file_loads_by_path_with_parameter_overrides(tmp_path):
    path = tmp_path / "my_walker.toml"
    path.write_text(COMPASS.replace('name = "compass"', 'name = "my_walker"'))
    m = load_model(str(path), {"m_h": "12.5", "a": 0.4})
    assert m.name == "my_walker" and m.params.m_h == 12.5 and m.params.a == 0.4
    assert get_model(str(path), m_h=12.5, a=0.4) == m
    r = step_map(m, np.array([-0.2, 0.2, 1.1, 0.4]), 0.05, backend="scipy")
    assert not r.fell and r.time > 0.3
    # pickled by its text and parameters; a basin's worker rebuilds it from module:qualname
    assert pickle.loads(pickle.dumps(m)) == m
    spec = B.make_spec(m, 0.05, np.array([-0.2, 0.2, 1.1, 0.4]), plane="dth1,dth2", grid=(1, 1))
    mod, qual = spec.model_class.split(":")  # what BasinSpec.model resolves on a fresh worker
    cls = getattr(importlib.import_module(mod), qual)
    assert cls(cls.Params(**spec.params)) == m


def test_parameters_are_validated_against_their_declared_ranges():
    with pytest.raises(
        ParameterError, match=r"invalid m = -1.0: expected 0.0 < value <= 10000.0 kg"
    ):
        load_model("compass", {"m": -1.0})
    with pytest.raises(ParameterError, match=r"invalid spokes = 2.0: expected 5.0 <= value"):
        load_model("rimless", {"spokes": 2.0})
    with pytest.raises(ParameterError, match="a parameter of the compass model: a, b, g, m, m_h"):
        load_model("compass", {"mass": 1.0})
    with pytest.raises(ParameterError, match="invalid g = 'fast': expected a number"):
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
