"""``bipedlab passive mujoco`` as a user runs it: the walk's numbers, the figure, and one-line errors."""

import json

import pytest
from cli_runner import run_in_process as run

from bipedlab.errors import OptionalDependencyError
from bipedlab.lipm.robot_model import require_mujoco

try:  # through bipedlab, which picks the offscreen GL backend before MuJoCo's first import
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("the sim extra (mujoco) is not installed", allow_module_level=True)


def test_json_has_the_walk_against_the_hybrid_model_and_the_figure(capsys, tmp_path):
    fig = tmp_path / "mujoco.png"
    code, out, err = run(
        capsys,
        "passive",
        "mujoco",
        "--model",
        "compass",
        "--steps",
        "1",
        "--json",
        "--out",
        str(fig),
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["model"] == "compass" and d["controller"] == "none"
    assert d["steps_walked"] == 1 and d["fell"] is False and d["fall_reason"] is None
    assert abs(d["period_error"]) < 0.01 and abs(d["step_length_error"]) < 0.01
    assert len(d["step_times"]) == 1 and len(d["states"]) == 2 and len(d["states"][0]) == 4
    assert d["contact"]["integrator"] == "RK4" and d["contact"]["solref"][0] == 0.0
    assert d["figure"] == str(fig) and b"matplotlib" in fig.read_bytes()[:4096].lower()


def test_table_for_the_stabilized_torso_walker(capsys):
    code, out, err = run(
        capsys, "passive", "mujoco", "--model", "torso", "--controller", "pole", "--steps", "1"
    )
    assert code == 0, err
    assert "pole_placement" in out and "1 of 1" in out and "period" in out
    assert "pure damper" in out and "RK4" in out


def _error(capsys, *args):
    code, out, err = run(capsys, "passive", "mujoco", *args)
    assert code == 2, (out, err)
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def test_bad_input_is_one_line_naming_the_option(capsys, tmp_path):
    assert "--model" in _error(capsys, "--model", "nope")
    err = _error(capsys, "--model", "kneed")
    assert "--model" in err and "torso, compass" in err
    assert "--slope" in _error(capsys, "--model", "compass", "--slope", "0.7")
    assert "--steps" in _error(capsys, "--steps", "0")
    assert "--steps" in _error(capsys, "--steps", "1001")
    assert "--video" in _error(capsys, "--video", str(tmp_path / "walk.avi"))
    assert "--out" in _error(capsys, "--out", str(tmp_path / "walk.txt"))
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert "--out" in _error(capsys, "--out", str(blocker / "fig.png"))
    assert "--param" in _error(capsys, "--param", "m_u=-1")
    assert "--param m_h" in _error(capsys, "--param", "m_h=0")


def test_files_bipedlab_did_not_write_are_kept(capsys, tmp_path):
    for option, name in (("--out", "fig.png"), ("--video", "walk.gif")):
        path = tmp_path / name
        path.write_bytes(b"someone else's file")
        err = _error(capsys, "--model", "compass", "--steps", "1", option, str(path))
        assert option in err and "not overwritten" in err
        assert path.read_bytes() == b"someone else's file"
