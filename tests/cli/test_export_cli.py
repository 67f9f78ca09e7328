"""``bipedlab lipm export`` and ``sim walk --export/--plots/--viewer`` as a user runs them."""

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cli_runner import run_in_process as run

from bipedlab.export import read_bag, read_joint_table

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def walk_csv(tmp_path_factory):
    from bipedlab.lipm.pattern import plan_walk

    path = tmp_path_factory.mktemp("plan") / "walk.csv"
    plan_walk("op3", distance=0.5).to_csv(path)
    return path


def test_lipm_export_both_formats(capsys, walk_csv, tmp_path):
    from bipedlab.lipm.pattern import WalkPattern

    pattern = WalkPattern.from_csv(walk_csv)
    code, out, err = run(
        capsys,
        "lipm",
        "export",
        str(walk_csv),
        "--format",
        "joint-table",
        "--out",
        str(tmp_path / "t.csv"),
        "--units",
        "deg",
        "--json",
    )
    assert code == 0, err
    info = json.loads(out)
    assert info["samples"] == 532 and info["units"] == "deg" and info["robot"] == "op3"
    table = read_joint_table(tmp_path / "t.csv")
    np.testing.assert_allclose(np.radians(table.values[::5]), pattern.joint_angles[::4], atol=1e-12)
    code, out, err = run(
        capsys,
        "lipm",
        "export",
        str(walk_csv),
        "--format",
        "ros2-bag",
        "--out",
        str(tmp_path / "bag"),
    )
    assert code == 0, err and "ros2-bag" in out
    np.testing.assert_array_equal(read_bag(tmp_path / "bag")["positions"], pattern.joint_angles)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--format", "urdf"], "--format"),
        (["--format", "joint-table", "--period", "0"], "--period"),
        (["--format", "joint-table", "--units", "furlongs"], "--units"),
        (["--format", "joint-table", "--robot", "af10"], "--robot"),
        (["--format", "joint-table", "--out", "FOREIGN"], "bipedlab did not write it"),
    ],
)
def test_lipm_export_bad_input_is_one_line_and_exit_2(capsys, walk_csv, tmp_path, args, needle):
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("mine\n")
    args = [str(foreign) if a == "FOREIGN" else a for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "x.csv")]
    code, _out, err = run(capsys, "lipm", "export", str(walk_csv), *args)
    assert code == 2 and needle in err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error:")
    assert foreign.read_text() == "mine\n"


def test_sim_walk_exports_what_was_measured_and_plots(capsys, tmp_path):
    pytest.importorskip("mujoco", reason="the sim extra (mujoco) is not installed")
    code, out, err = run(
        capsys,
        "sim",
        "walk",
        "--robot",
        "af10",
        "--distance",
        "0.3",
        "--export",
        str(tmp_path / "walk.csv"),
        "--export-format",
        "joint-table",
        "--plots",
        str(tmp_path / "figs"),
        "--json",
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["export"]["source"] == "measured" and d["export"]["format"] == "joint-table"
    assert [Path(p).name for p in d["plots"]] == [
        "af10_sim_com_capture.png",
        "af10_sim_cop_zmp.png",
        "af10_sim_foot_placement.png",
        "af10_sim_joints.png",
    ]
    assert all(Path(p).stat().st_size > 20_000 for p in d["plots"])
    table = read_joint_table(tmp_path / "walk.csv")
    # The measured walk runs past the plan for playback.HOLD_TIME (1 s) of standing.
    assert table.source == "measured" and table.time[-1] >= d["duration"] + 1.0 - 0.01


def test_sim_walk_refuses_a_foreign_export_before_simulating(capsys, tmp_path):
    pytest.importorskip("mujoco", reason="the sim extra (mujoco) is not installed")
    (tmp_path / "bag").mkdir()
    start = time.perf_counter()
    code, _out, err = run(
        capsys, "sim", "walk", "--robot", "af10", "--export", str(tmp_path / "bag")
    )
    assert code == 2 and "--export" in err and "bipedlab did not write it" in err
    assert time.perf_counter() - start < 2.0  # refused up front, not after a 10 s walk


def test_viewer_without_a_display_is_one_line_and_exit_2(capsys, monkeypatch):
    pytest.importorskip("mujoco", reason="the sim extra (mujoco) is not installed")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _out, err = run(capsys, "sim", "walk", "--robot", "af10", "--distance", "0.3", "--viewer")
    assert code == 2 and "--viewer needs a display" in err and len(err.strip().splitlines()) == 1


def test_viewer_with_a_display_that_does_not_answer(capsys, monkeypatch):
    pytest.importorskip("glfw", reason="glfw (a dependency of mujoco) is not installed")
    monkeypatch.setenv("DISPLAY", ":987")  # no X server there
    code, _out, err = run(capsys, "sim", "walk", "--robot", "af10", "--distance", "0.3", "--viewer")
    assert code == 2 and "GLFW could not" in err and len(err.strip().splitlines()) == 1


LIVE = """
import time
from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.robots import get_robot
from bipedlab.sim import load_sim_model, simulate_walk
from bipedlab.sim.viewer import LiveViewer, check_display
check_display()
pattern = plan_walk("af10", distance=0.3)
sim = load_sim_model(get_robot("af10"))
with LiveViewer(sim.model) as viewer:
    start = time.perf_counter()
    report = simulate_walk(pattern, model=sim, settle_time=0.2, hold_time=0.2, on_tick=viewer)
    wall = time.perf_counter() - start
print(viewer.ticks, report.sim_time, wall, flush=True)
"""


@pytest.mark.skipif(
    shutil.which("Xvfb") is None,
    reason="Xvfb is not installed (apt-get install xvfb): the live viewer needs an X display",
)
def test_live_viewer_plays_in_real_time_under_xvfb(tmp_path):
    pytest.importorskip("mujoco", reason="the sim extra (mujoco) is not installed")
    display = f":{200 + os.getpid() % 500}"
    xvfb = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", "800x600x24"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        time.sleep(1.0)
        env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(ROOT)}
        # A process of its own: a viewer window is process-wide GL state.
        done = subprocess.run(
            [sys.executable, "-c", LIVE],
            check=False,
            env=env,
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=120,
        )
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
    assert done.returncode == 0, done.stderr[-2000:]
    ticks, sim_time, wall = (float(x) for x in done.stdout.split()[-3:])
    assert ticks == pytest.approx(sim_time / 0.004, abs=2)  # every control tick was shown
    assert wall >= 0.95 * sim_time  # paced: never faster than real time
