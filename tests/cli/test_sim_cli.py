"""``bipedlab sim walk | speed-study`` as a user runs them."""

import json

import pytest
from cli_runner import run_in_process as run

from bipedlab.errors import OptionalDependencyError
from bipedlab.lipm.robot_model import require_mujoco

try:  # through bipedlab, which picks the offscreen GL backend before MuJoCo's first import
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("the sim extra (mujoco) is not installed", allow_module_level=True)


def test_walk_json_has_the_documented_keys(capsys):
    code, out, err = run(capsys, "sim", "walk", "--robot", "af10", "--distance", "0.5", "--json")
    assert code == 0, err
    d = json.loads(out)
    for key in (
        "fell",
        "fall_time",
        "distance",
        "duration",
        "lateral_drift",
        "heading_error_deg",
        "max_tilt_deg",
        "cop_tracking_rms",
        "robot",
        "real_time_factor",
        "speed",
        "generator",
    ):
        assert key in d
    assert d["robot"] == "af10" and d["fell"] is False and d["fall_time"] is None
    assert d["distance"] == pytest.approx(0.5, abs=0.05)


def test_walk_table_with_preview_feedback_turn_and_push(capsys):
    code, out, err = run(
        capsys,
        "sim",
        "walk",
        "--robot",
        "af10",
        "--distance",
        "0.6",
        "--generator",
        "preview",
        "--feedback",
        "--turn",
        "20",
        "--push",
        "0.2@1.5",
    )
    assert code == 0, err
    assert "preview / on" in out and "+0.2 N s lateral" in out and "real-time factor" in out


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--push", "0.3"], "--push"),
        (["--push", "abc@1"], "--push"),
        (["--robot", "asimo"], "robot"),
        (["--robot", "/no/such/scene.xml"], "No such file"),
        (["--generator", "spline"], "generator"),
        (["--step-width", "0.001"], "--step-width"),
        (["--turn", "1000"], "--turn"),
        (["--video", "walk.avi"], "--video"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, args, needle):
    code, out, err = run(capsys, "sim", "walk", "--distance", "0.3", *args)
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1 and err.startswith("error:")


def test_speed_study_json_and_resume(capsys, tmp_path):
    args = (
        "sim",
        "speed-study",
        "--robot",
        "af10",
        "--out",
        str(tmp_path),
        "--generators",
        "lipm",
        "--step-lengths",
        "0.1:0.1:0.1",
        "--single-supports",
        "0.34:0.34:0.1",
        "--distance",
        "0.4",
        "--json",
    )
    code, out, err = run(capsys, *args)
    assert code == 0, err
    d = json.loads(out)
    assert d["robot"] == "af10" and len(d["trials"]) == 1
    assert d["trials"][0]["outcome"] == "walked"
    assert (tmp_path / "speed_study_af10.json").is_file()
    assert (tmp_path / "speed_study_af10.png").is_file()
    code, out2, err = run(capsys, *args)  # resumes: same answer from the file
    assert code == 0 and json.loads(out2)["trials"] == d["trials"]


def test_speed_study_bad_range_is_one_line(capsys, tmp_path):
    code, out, err = run(
        capsys,
        "sim",
        "speed-study",
        "--robot",
        "af10",
        "--out",
        str(tmp_path),
        "--step-lengths",
        "0.1:0.05",
    )
    assert code == 2 and "--step-lengths" in err and len(err.strip().splitlines()) == 1


def test_without_mujoco_the_error_names_the_extra(capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    code, out, err = run(capsys, "sim", "walk", "--distance", "0.3")
    assert code == 2 and "pip install 'bipedlab[sim]'" in err and len(err.strip().splitlines()) == 1


def _one_line(code, err, needle):
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], (
        err
    )
    assert "Traceback" not in err


def test_walk_push_after_the_walk_is_refused_not_ignored(capsys):
    code, out, err = run(capsys, "sim", "walk", "--distance", "0.3", "--push", "0.3@100", "--json")
    _one_line(code, err, "--push time")
    assert out == ""


def test_walk_bad_robot_file_names_robot(capsys, tmp_path):
    bad = tmp_path / "scene.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    for path in (tmp_path / "missing.xml", bad):
        code, out, err = run(capsys, "sim", "walk", "--distance", "0.3", "--robot", str(path))
        _one_line(code, err, "--robot")


def test_model_is_not_a_sim_option(capsys):
    """--model means a passive walker everywhere; a 3D robot file goes to --robot."""
    code, _, err = run(capsys, "sim", "walk", "--model", "x.xml")
    _one_line(code, err, "--model")


@pytest.mark.parametrize(
    "args, needle",
    [
        (("--distance", "nan"), "--distance"),  # was a JSON-encoder traceback
        (("--distance", "-1"), "--distance"),  # was: every trial 'unplannable', exit 0
        (("--single-supports", "0:0.34:0.34"), "--single-supports"),
        (("--step-lengths", "-0.1:0.1:0.1"), "--step-lengths"),
        (("--generators", "lipm,mpc"), "--generators"),
    ],
)
def test_speed_study_bad_values_are_one_line(capsys, tmp_path, args, needle):
    code, out, err = run(
        capsys, "sim", "speed-study", "--robot", "af10", "--out", str(tmp_path / "s"), *args
    )
    _one_line(code, err, needle)
    assert not (tmp_path / "s" / "speed_study_af10.json").exists()


def test_speed_study_out_that_is_a_file_is_one_line(capsys, tmp_path):
    (tmp_path / "a_file").write_text("x")
    for out in ("a_file", "a_file/sub"):
        code, _, err = run(
            capsys, "sim", "speed-study", "--robot", "af10", "--out", str(tmp_path / out)
        )
        _one_line(code, err, "--out")
