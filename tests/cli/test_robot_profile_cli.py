"""``bipedlab robot profile`` and ``--profile`` as a user runs them."""

import json
import tomllib

from cli_runner import run_in_process as run


def test_the_profile_prints_as_toml_writes_and_reads_back(capsys, tmp_path):
    code, out, err = run(capsys, "robot", "profile", "af10")
    assert code == 0, err
    assert out.startswith("# bipedlab robot profile of af10")
    table = tomllib.loads(out)
    assert table["robot"] == "af10" and {"gait", "walking", "servos"} <= set(table)
    path = tmp_path / "mine.toml"
    code, out, err = run(capsys, "robot", "profile", "af10", "--out", str(path))
    assert code == 0, err and path.is_file()
    # edited and passed back, it is what the robot walks with
    path.write_text(path.read_text().replace("step_time = ", "step_time = 0.5 #", 1))
    code, out, err = run(capsys, "robot", "profile", "af10", "--profile", str(path), "--json")
    assert code == 0, err
    info = json.loads(out)
    assert info["walking"]["step_time"] == 0.5 and info["source"] == str(path)


def test_a_named_profile_and_bad_ones_are_one_line_exit_2(capsys, tmp_path):
    code, out, err = run(capsys, "robot", "profile", "af10", "--profile", "op3-forward")
    assert code == 2 and "--profile" in err and "a profile of 'af10'" in err
    assert len(err.strip().splitlines()) == 1
    code, out, err = run(capsys, "robot", "profile", "af10", "--profile", str(tmp_path / "no.toml"))
    assert code == 2 and "--profile" in err and "op3-turn" in err
    bad = tmp_path / "bad.toml"
    bad.write_text("[walking]\nstep_tme = 1\n")
    code, out, err = run(
        capsys,
        "sim",
        "walk",
        "--robot",
        "af10",
        "--vx",
        "0.1",
        "--duration",
        "1",
        "--profile",
        str(bad),
    )
    assert code == 2 and "walking.step_tme" in err and len(err.strip().splitlines()) == 1
    foreign = tmp_path / "notes.toml"
    foreign.write_text("mine\n")
    code, out, err = run(capsys, "robot", "profile", "af10", "--out", str(foreign))
    assert code == 2 and "--out" in err and foreign.read_text() == "mine\n"
