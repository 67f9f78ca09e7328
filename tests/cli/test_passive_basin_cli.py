"""``bipedlab passive basin`` as a user runs it."""

import json

import numpy as np
import pytest
from cli_runner import run_in_process as cli


def test_basin_json_files_and_plot(capsys, tmp_path):
    out, png = tmp_path / "basin.npz", tmp_path / "basin.png"
    code, stdout, err = cli(
        capsys,
        "passive",
        "basin",
        "--slope",
        "0.05",
        "--plane",
        "th1,dth1",
        "--span",
        "0.002,0.02",
        "--grid",
        "5x4",
        "--steps",
        "4",
        "--out",
        str(out),
        "--plot",
        str(png),
        "--json",
    )
    assert code == 0, err
    d = json.loads(stdout)
    assert d["grid"] == [5, 4] and d["points"] == 20 and d["plane"] == ["th1", "dth1"]
    assert d["controller"] == "none" and d["converged"] == 0  # the passive gait is unstable
    assert d["x_star"][0] == pytest.approx(-0.19697, abs=1e-5)
    with np.load(out) as z:
        assert z["steps"].shape == (5, 4) and z["steps"].max() <= 4
        np.testing.assert_allclose(z["offsets_a"], np.linspace(-0.002, 0.002, 5))
        assert int((z["steps"] < 4).sum()) == 20 - d["survived_all"]
    assert png.stat().st_size > 10_000 and d["plot"] == str(png)


def test_basin_with_the_pole_placement_stabilizer_converges_near_the_gait(capsys, tmp_path):
    out = tmp_path / "b.npz"
    code, stdout, err = cli(
        capsys,
        "passive",
        "basin",
        "--controller",
        "pole",
        "--span",
        "0.0005,0.005",
        "--grid",
        "3x3",
        "--steps",
        "30",
        "--out",
        str(out),
        "--json",
    )
    assert code == 0, err
    d = json.loads(stdout)
    assert d["controller"] == "pole_placement" and d["converged"] == 9 and len(d["gain"]) == 6


def test_table_for_people(capsys, tmp_path):
    code, stdout, err = cli(
        capsys,
        "passive",
        "basin",
        "--grid",
        "2x2",
        "--steps",
        "2",
        "--out",
        str(tmp_path / "b.npz"),
    )
    assert code == 0, err
    assert "Basin of the long gait" in stdout and "steps/s" in stdout and "converged" in stdout


@pytest.mark.parametrize(
    "args, name",
    [
        (("--plane", "th3,foo"), "--plane"),
        (("--plane", "th1,th2"), "--plane"),
        (("--grid", "40by40"), "--grid"),
        (("--grid", "0x3"), "--grid"),
        (("--span", "0.1,0.2,0.3"), "--span"),
        (("--controller", "pid"), "--controller"),
        (("--controller", "pole", "--gain", "1,2,3,4,5,6"), "--gain"),
        (("--gain", "1,2,3"), "--gain"),
        (("--scheduler", "nowhere"), "--scheduler"),
        (("--steps", "0"), "--steps"),
        (("--gait", "medium"), "--gait"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, args, name):
    code, stdout, err = cli(capsys, "passive", "basin", "--out", str(tmp_path / "b.npz"), *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and name in lines[0]
    assert not (tmp_path / "b.npz").exists()


@pytest.mark.parametrize(
    "args, name",
    [
        (("--tile", "0"), "--tile"),
        (("--rtol", "nan"), "--rtol"),
        (("--conv-tol", "-1"), "--conv-tol"),
        (("--workers", "0"), "--workers"),
    ],
)
def test_library_names_become_the_options(capsys, tmp_path, args, name):
    code, stdout, err = cli(capsys, "passive", "basin", "--out", str(tmp_path / "b.npz"), *args)
    assert code == 2 and err.count("\n") == 1 and f"invalid {name} =" in err, err


@pytest.mark.parametrize("plot", ["basin.txt", "a_file/basin.png"])
def test_bad_plot_path_fails_before_the_work(capsys, tmp_path, plot):
    (tmp_path / "a_file").write_text("x")
    code, stdout, err = cli(
        capsys,
        "passive",
        "basin",
        "--grid",
        "2x2",
        "--steps",
        "2",
        "--out",
        str(tmp_path / "b.npz"),
        "--plot",
        str(tmp_path / plot),
    )
    assert code == 2 and err.count("\n") == 1 and "--plot" in err, err
    assert not (tmp_path / "b.npz").exists()


def test_a_walker_without_torso_gets_a_plane_it_has(capsys, tmp_path):
    code, stdout, err = cli(
        capsys,
        "passive",
        "basin",
        "--model",
        "compass",
        "--grid",
        "2x2",
        "--steps",
        "2",
        "--out",
        str(tmp_path / "b.npz"),
        "--json",
    )
    assert code == 0, err
    assert json.loads(stdout)["plane"] == ["th1", "dth1"]


def test_unreachable_scheduler_is_one_line(capsys, tmp_path):
    pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        code, stdout, err = cli(
            capsys,
            "passive",
            "basin",
            "--grid",
            "2x2",
            "--steps",
            "2",
            "--out",
            str(tmp_path / "b.npz"),
            "--scheduler",
            "tcp://127.0.0.1:1",
        )
    assert code == 2 and err.count("\n") == 1 and "--scheduler" in err, err


def test_out_refuses_a_file_it_did_not_write_and_a_basin_of_another_run(capsys, tmp_path):
    notes = tmp_path / "notes.npz"
    notes.write_text("my notes")
    code, _, err = cli(
        capsys, "passive", "basin", "--grid", "2x2", "--steps", "2", "--out", str(notes)
    )
    assert (
        code == 2 and "--out" in err and "not a basin" in err and len(err.strip().splitlines()) == 1
    )
    assert notes.read_text() == "my notes"  # untouched
    out = tmp_path / "b.npz"
    assert (
        cli(capsys, "passive", "basin", "--grid", "2x2", "--steps", "2", "--out", str(out))[0] == 0
    )
    before = out.read_bytes()
    code, _, err = cli(
        capsys, "passive", "basin", "--grid", "3x2", "--steps", "2", "--out", str(out)
    )
    assert code == 2 and "another specification" in err and out.read_bytes() == before
    # the same run again may rewrite its own file
    assert (
        cli(capsys, "passive", "basin", "--grid", "2x2", "--steps", "2", "--out", str(out))[0] == 0
    )


def test_out_must_be_an_npz(capsys, tmp_path):
    code, stdout, err = cli(capsys, "passive", "basin", "--out", str(tmp_path / "b.txt"))
    assert code == 2 and "--out" in err and ".npz" in err and not (tmp_path / "b.txt").exists()
