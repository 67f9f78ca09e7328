"""``bipedlab sim walk --commands FILE | --vx/--vy/--wz/--duration`` (walking on command)."""

import json

import pytest
from cli_runner import run_in_process as run

from bipedlab.errors import OptionalDependencyError
from bipedlab.lipm.robot_model import require_mujoco

try:
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("the sim extra (mujoco) is not installed", allow_module_level=True)

from bipedlab.lipm.robot_model import BUILTIN_MODELS, find_model_file  # noqa: E402

requires_op3 = pytest.mark.skipif(
    find_model_file("op3") is None,
    reason=f"the ROBOTIS OP3 model is absent: put it at {BUILTIN_MODELS['op3'].dev_path.as_posix()} "
    "(relative to the repository root) or set $BIPEDLAB_OP3_XML",
)

KEYS = (
    "final_pose",
    "mean_speed",
    "turn_rate",
    "segments",
    "steps_adjusted",
    "min_cop_margin",
    "saturated_fraction",
    "pushes_survived",
)


@requires_op3
def test_walk_on_a_command_file_json_has_the_issue_keys(capsys, tmp_path):
    table = tmp_path / "cmd.csv"
    table.write_text("t,vx,vy,wz\n0,0.15,0,0\n1.5,0,0,0\n")
    code, out, err = run(
        capsys, "sim", "walk", "--robot", "op3", "--commands", str(table), "--json"
    )
    assert code == 0, err
    s = json.loads(out)
    for key in KEYS:
        assert key in s
    assert len(s["segments"]) == 1 and s["segments"][0]["command"] == [0.15, 0.0, 0.0]
    assert len(s["final_pose"]) == 3


def _one_line(code, err, needle):
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert lines[0].startswith("error:") and needle in lines[0], err


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--vx", "0.2"), "--duration"),
        (("--vx", "7", "--duration", "2"), "--vx"),
        (("--commands", "/nonexistent.csv"), "--commands"),
        (("--commands", "cmd.csv", "--vx", "0.1"), "--commands"),
    ],
)
def test_bad_command_input_is_one_line_and_exit_2(capsys, args, needle):
    code, out, err = run(capsys, "sim", "walk", "--robot", "op3", *args)
    _one_line(code, err, needle)


@requires_op3
def test_command_study_cli_writes_results_and_a_figure_and_resumes(capsys, tmp_path):
    args = ("sim", "speed-study", "--commanded", "--robot", "op3", "--out", str(tmp_path))
    args += ("--axes", "turning", "--speeds", "0.3", "--duration", "1.5", "--json")
    code, out, err = run(capsys, *args)
    assert code == 0, err
    s = json.loads(out)
    assert [t["command"] for t in s["trials"]] == [0.3]
    assert (tmp_path / "command_study_op3.png").stat().st_size > 10_000
    before = (tmp_path / "command_study_op3.json").read_text()
    code, out, err = run(capsys, *args)  # resumed: nothing to run, the same trials
    assert code == 0, err
    assert json.loads(out)["trials"] == s["trials"]
    assert json.loads((tmp_path / "command_study_op3.json").read_text()) == json.loads(before)


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--axes", "upward"), "--axes"),
        (("--speeds", "fast"), "--speeds"),
        (("--duration", "0.1"), "--duration"),
        (("--distance", "2"), "--distance"),
        (("--generators", "lipm"), "--generators"),
    ],
)
def test_bad_command_study_input_is_one_line_and_exit_2(capsys, tmp_path, args, needle):
    code, out, err = run(capsys, "sim", "speed-study", "--commanded", "--out", str(tmp_path), *args)
    _one_line(code, err, needle)


@pytest.mark.parametrize(
    "args,needle", [(("--axes", "turning"), "--axes"), (("--duration", "5"), "--duration")]
)
def test_a_commanded_study_option_without_commanded_is_refused(capsys, tmp_path, args, needle):
    code, out, err = run(capsys, "sim", "speed-study", "--out", str(tmp_path), *args)
    _one_line(code, err, needle)


@pytest.mark.parametrize(
    "extra, name",
    [
        (("--distance", "2"), "--distance"),
        (("--feedback",), "--feedback"),
        (("--turn", "30"), "--turn"),
    ],
)
def test_a_planned_walk_option_with_a_command_is_refused_not_ignored(capsys, extra, name):
    code, out, err = run(capsys, "sim", "walk", "--vx", "0.1", "--duration", "1", *extra)
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and name in lines[0] and "planned" in lines[0], err


@requires_op3
def test_a_walk_on_command_writes_its_figure(capsys, tmp_path):
    args = ("sim", "walk", "--robot", "op3", "--vx", "0.1", "--duration", "1")
    code, out, err = run(capsys, *args, "--plots", str(tmp_path), "--json")
    assert code == 0, err
    png = tmp_path / "op3_command_walk.png"
    assert json.loads(out)["plots"] == [str(png)]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    png.write_text("not a figure")  # a file bipedlab did not write is refused, not replaced
    code, out, err = run(capsys, *args, "--plots", str(tmp_path))
    assert code == 2 and "--plots" in err
    assert png.read_text() == "not a figure"
