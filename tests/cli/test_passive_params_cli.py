"""``--param KEY=VALUE`` on the passive commands and ``passive models``, through the in-process runner."""

import json

import pytest
from cli_runner import run_in_process as cli


def test_param_changes_the_walker_and_the_gait(capsys):
    code, out, err = cli(capsys, "passive", "gait", "--json")
    assert code == 0, err
    base = json.loads(out)
    code, out, err = cli(capsys, "passive", "gait", "--param", "m_u=8", "--json")
    assert code == 0, err
    heavy = json.loads(out)
    # a lighter torso gives another gait; its COT is still the energy balance sin(slope)
    assert abs(heavy["period"] - base["period"]) > 1e-4
    assert heavy["cost_of_transport"] == pytest.approx(0.049979, abs=1e-5)


def test_models_lists_every_walker_with_its_declared_ranges(capsys):
    code, out, err = cli(capsys, "passive", "models", "--json")
    assert code == 0, err
    models = {m["name"]: m for m in json.loads(out)["models"]}
    assert {"torso", "compass", "simplest", "rimless"} <= set(models)
    m_u = next(p for p in models["torso"]["params"] if p["name"] == "m_u")
    assert m_u["unit"] == "kg" and m_u["range"] == "(0.0, 10000.0]"


@pytest.mark.parametrize(
    "args, shown",
    [
        (("gait", "--param", "nosuch=1"), "--param nosuch"),
        (("gait", "--param", "m_u=-1"), "--param m_u"),
        (("gait", "--param", "m_u=abc"), "--param m_u"),
        (("gait", "--param", "m_u"), "--param"),
        (("simulate", "--model", "compass", "--param", "m_u=1"), "--param m_u"),
        (("gait", "--model", "nosuch"), "--model"),
        (("models", "--model", "missing.toml"), "--model"),
    ],
)
def test_bad_params_are_one_line_naming_the_option(capsys, args, shown):
    code, out, err = cli(capsys, "passive", *args)
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and shown in lines[0], err
