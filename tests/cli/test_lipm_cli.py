"""``bipedlab lipm plan | plot | animate`` as a user runs them."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from cli_runner import run_in_process as run
from PIL import Image

from bipedlab.lipm.robot_model import find_model_file


def test_plan_json_has_the_documented_keys_and_the_demo_numbers(capsys):
    code, out, err = run(
        capsys,
        "lipm",
        "plan",
        "--robot",
        "af10",
        "--step-length",
        "0.2",
        "--step-width",
        "0.05",
        "--single-support",
        "0.34",
        "--com-height",
        "0.3",
        "--distance",
        "2.8",
        "--json",
    )
    assert code == 0, err
    d = json.loads(out)
    for key in ("steps", "distance", "duration", "final_com_velocity", "max_joint_speed", "robot"):
        assert key in d
    assert d["robot"] == "af10" and d["steps"] == 15
    assert d["distance"] == pytest.approx(2.8, abs=1e-9)
    assert len(d["final_com_velocity"]) == 2 and math.hypot(*d["final_com_velocity"]) < 0.01
    assert d["steady_step_length"] == pytest.approx(0.2)
    assert d["duration"] == pytest.approx(6.6)
    assert 0 < d["max_joint_speed"] < 50


@pytest.mark.skipif(
    find_model_file("op3") is None, reason="the ROBOTIS OP3 model file is absent on this machine"
)
def test_plan_writes_every_column_and_prints_a_table(capsys, tmp_path):
    csv = tmp_path / "walk.csv"
    code, out, err = run(
        capsys,
        "lipm",
        "plan",
        "--robot",
        "op3",
        "--turn",
        "45",
        "--distance",
        "1.0",
        "--rate",
        "50",
        "--out",
        str(csv),
    )
    assert code == 0, err
    assert "distance" in out and "final pose" in out and "45.00" in out
    header = csv.read_text().splitlines()[1].split(",")
    for col in (
        "time",
        "com_x",
        "com_y",
        "com_z",
        "com_vx",
        "com_vy",
        "zmp_x",
        "zmp_y",
        "left_x",
        "left_yaw",
        "right_x",
        "right_yaw",
        "support",
        "l_hip_yaw",
        "l_knee",
        "r_ank_roll",
    ):
        assert col in header
    assert len(header) == 20 + 12
    rows = np.loadtxt(csv, delimiter=",", skiprows=2)
    assert rows[1, 0] - rows[0, 0] == pytest.approx(0.02)


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--single-support", "-0.1"],
            r"invalid --single-support = -0\.1: expected 0\.05 <= value",
        ),
        (["--step-length", "1.0"], r"invalid --step-length = 1\.0: expected .*<= 0\.26 m"),
        (["--com-height", "0.5"], r"invalid --com-height = 0\.5: expected .*< 0\.365 m"),
        (["--step-width", "0.01"], r"invalid --step-width = 0\.01: expected 0\.045 <= value"),
        (
            ["--robot", "asimo"],
            r"invalid --robot = 'asimo': expected af10, op3, t1 or an MJCF/URDF",
        ),
        (["--turn", "1000"], r"invalid --turn = 1000\.0: expected -720\.0 <= value <= 720\.0 deg"),
        (["--goal", "1,2"], r"invalid --goal = '1,2': expected exactly 3"),
        (["--rate", "0"], r"invalid --rate = 0\.0: expected 10\.0 <= value"),
    ],
)
def test_bad_plan_input_exits_2_with_one_line_naming_option_and_range(capsys, args, message):
    code, out, err = run(capsys, "lipm", "plan", *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert __import__("re").search(message, lines[0]), lines[0]


def test_plot_and_animate_a_missing_csv_exit_2(capsys, tmp_path):
    for cmd in ("plot", "animate"):
        code, _, err = run(
            capsys, "lipm", cmd, str(tmp_path / "nope.csv"), "--out", str(tmp_path / "x")
        )
        assert code == 2 and "invalid CSV" in err and "existing walk CSV" in err


@pytest.fixture(scope="module")
def short_walk(tmp_path_factory):
    from bipedlab.lipm.pattern import plan_walk

    path = tmp_path_factory.mktemp("walk") / "short.csv"
    walk = plan_walk("af10", distance=0.3, rate=50)
    walk.to_csv(path)
    return path, walk


def test_plot_writes_the_three_figures(capsys, short_walk, tmp_path):
    csv, _ = short_walk
    code, out, err = run(
        capsys, "lipm", "plot", str(csv), "--out", str(tmp_path / "figs"), "--json"
    )
    assert code == 0, err
    files = json.loads(out)["files"]
    assert [f.split("/")[-1] for f in files] == ["top_view.png", "com_zmp.png", "joint_angles.png"]
    for f in files:
        with Image.open(f) as im:
            assert im.format == "PNG" and im.size[0] > 500 and im.size[1] > 300
            assert len(np.unique(np.asarray(im.convert("L")))) > 20  # not a blank canvas


def test_animate_writes_a_gif_with_one_frame_per_1_over_fps_seconds(capsys, short_walk, tmp_path):
    csv, walk = short_walk
    gif = tmp_path / "walk.gif"
    code, out, err = run(
        capsys, "lipm", "animate", str(csv), "--out", str(gif), "--fps", "2", "--json"
    )
    assert code == 0, err
    expected = int(math.floor(walk.duration * 2 + 1e-9)) + 1
    assert json.loads(out)["frames"] == expected
    with Image.open(gif) as im:
        assert im.n_frames == expected
        assert im.info["duration"] == 500  # ms per frame: real time at 2 frames/s


def test_the_console_script_exits_2_on_bad_input():
    r = subprocess.run(
        [sys.executable, "-m", "bipedlab", "lipm", "plan", "--com-height", "1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2 and "--com-height" in r.stderr


def test_plan_with_the_preview_generator_walks_the_same_distance_and_stops(capsys):
    code, out, err = run(capsys, "lipm", "plan", "--generator", "preview", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["generator"] == "preview"
    assert d["distance"] == pytest.approx(2.8, abs=1e-9)
    assert math.hypot(*d["final_com_velocity"]) < 0.01
    code, out, err = run(capsys, "lipm", "plan", "--generator", "mpc")
    assert code == 2 and "--generator" in err


def _one_line(code, err, needle):
    lines = err.strip().splitlines()
    assert (
        code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0]
    ), err
    assert "Traceback" not in err


@pytest.mark.parametrize("out", ["folder", "a_file/walk.csv"])
def test_plan_unwritable_out_is_one_line(capsys, tmp_path, out):
    (tmp_path / "folder").mkdir()
    (tmp_path / "a_file").write_text("x")
    code, _, err = run(capsys, "lipm", "plan", "--distance", "0.3", "--out", str(tmp_path / out))
    _one_line(code, err, "--out")


@pytest.mark.parametrize(
    "args, needle",
    [
        (
            ["--goal", "1,0,0", "--distance", "1"],
            "--goal and --distance",
        ),  # was: --distance ignored
        (["--goal", "1,0,0", "--turn", "30"], "--goal and --turn"),
        (["--goal", "0,0,0"], "--goal"),  # was: a message naming no option
    ],
)
def test_plan_goal_conflicts_and_empty_goal(capsys, args, needle):
    code, _, err = run(capsys, "lipm", "plan", *args)
    _one_line(code, err, needle)


def test_plot_refuses_binary_and_truncated_csv(capsys, short_walk, tmp_path):
    csv, _ = short_walk
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xb2\xff\x00")
    truncated = tmp_path / "truncated.csv"
    truncated.write_text("\n".join(csv.read_text().splitlines()[:3]) + "\n")
    for path in (binary, truncated):
        code, _, err = run(capsys, "lipm", "plot", str(path), "--out", str(tmp_path / "figs"))
        _one_line(code, err, "invalid CSV")


def test_plot_and_animate_bad_out_fail_before_drawing(capsys, short_walk, tmp_path):
    csv, _ = short_walk
    (tmp_path / "a_file").write_text("x")
    code, _, err = run(capsys, "lipm", "plot", str(csv), "--out", str(tmp_path / "a_file"))
    _one_line(code, err, "--out")
    for out in ("walk.mp4", "a_file/walk.gif"):
        code, _, err = run(capsys, "lipm", "animate", str(csv), "--out", str(tmp_path / out))
        _one_line(code, err, "--out")


def test_a_robot_from_its_own_file_is_named_by_its_model_and_plotted_with_robot(capsys, tmp_path):
    from bipedlab.lipm.robot_model import find_model_file

    scene = find_model_file("t1")
    if scene is None:
        pytest.skip("the Booster T1 model is absent (../shared/models/booster_t1/scene.xml)")
    mine = tmp_path / "my_scene.xml"
    mine.write_text(scene.read_text().replace('model="t1 scene"', 'model="my biped"'))
    (tmp_path / "t1.xml").write_text((scene.parent / "t1.xml").read_text())
    csv = tmp_path / "walk.csv"
    code, out, err = run(
        capsys,
        "lipm",
        "plan",
        "--robot",
        str(mine),
        "--distance",
        "0.5",
        "--out",
        str(csv),
        "--json",
    )
    assert code == 0, err
    assert json.loads(out)["robot"] == "my_biped"
    code, out, err = run(capsys, "lipm", "plot", str(csv), "--out", str(tmp_path / "fig"))
    assert code == 2 and "--robot" in err and "my_biped" in err
    code, out, err = run(
        capsys, "lipm", "plot", str(csv), "--out", str(tmp_path / "fig"), "--robot", str(mine)
    )
    assert code == 0, err
    assert (tmp_path / "fig" / "top_view.png").stat().st_size > 10_000
