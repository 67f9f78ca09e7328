"""``bipedlab robot inspect`` as a user runs it."""

import json

import pytest
from cli_runner import run_in_process as run

from bipedlab.errors import OptionalDependencyError
from bipedlab.lipm.robot_model import find_model_file, require_mujoco

try:
    require_mujoco()
except OptionalDependencyError:
    pytest.skip("reading model files needs the sim extra (mujoco)", allow_module_level=True)


def _scene(name):
    try:
        return find_model_file(name)
    except Exception:  # noqa: BLE001 - a bad $BIPEDLAB_T1_XML: skip as absent
        return None


def test_inspect_builtin_af10_json(capsys):
    code, out, err = run(capsys, "robot", "inspect", "af10", "--json")
    assert code == 0, err
    info = json.loads(out)
    assert info["name"] == "af10" and info["ik"] == "closed form"
    assert info["thigh"] == 0.15 and len(info["legs"]) == 2 and len(info["legs"][0]["joints"]) == 6


@pytest.mark.skipif(
    _scene("t1") is None,
    reason="the Booster T1 model is absent: put it at "
    "../shared/models/booster_t1/scene.xml or set $BIPEDLAB_T1_XML",
)
def test_inspect_t1_file_json(capsys):
    code, out, err = run(capsys, "robot", "inspect", str(_scene("t1")), "--json")
    assert code == 0, err
    info = json.loads(out)
    assert info["ik"] == "general (Newton)"
    assert info["joint_order"][:3] == ["hip_pitch", "hip_roll", "hip_yaw"]
    knee = info["legs"][0]["joints"][3]
    assert knee["servo"]["kind"] == "position" and knee["servo"]["kp"] == 75.0
    assert knee["upper"] == pytest.approx(2.34)
    assert info["mass"] == pytest.approx(31.6, abs=0.1)


@pytest.mark.parametrize(
    "content, needle",
    [
        (None, "No such file"),
        ("<mujoco><worldbody><body></mujoco>", "cannot load"),
        (
            '<mujoco><worldbody><body><freejoint/><geom size=".1"/></body></worldbody></mujoco>',
            "two feet",
        ),
    ],
)
def test_bad_files_are_one_line_exit_2(capsys, tmp_path, content, needle):
    path = tmp_path / "robot.xml"
    if content is not None:
        path.write_text(content)
    code, out, err = run(capsys, "robot", "inspect", str(path), "--json")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and needle in lines[0] and "Traceback" not in err
    assert out == ""


def test_urdf_is_written_loads_in_mujoco_and_never_overwrites_a_foreign_file(capsys, tmp_path):
    import mujoco

    out = tmp_path / "af10.urdf"
    code, text, err = run(capsys, "robot", "urdf", "af10", "--out", str(out), "--json")
    assert code == 0, err
    assert json.loads(text)["joints"] == 12
    assert mujoco.MjModel.from_xml_path(str(out)).njnt == 12  # the FK round trip: test_robot_model
    code, text, err = run(capsys, "robot", "urdf", "af10", "--out", str(out))  # its own: rewritten
    assert code == 0, err
    foreign = tmp_path / "mine.urdf"
    foreign.write_text("<robot name='mine'/>")
    code, text, err = run(capsys, "robot", "urdf", "af10", "--out", str(foreign))
    assert code == 2 and "--out" in err and foreign.read_text() == "<robot name='mine'/>"


FIVE_JOINT_LEGS = """<mujoco><worldbody><geom name="floor" type="plane" size="0 0 1"/>
<body name="pelvis" pos="0 0 0.6"><freejoint/><geom type="box" size="0.1 0.15 0.1"/>
{legs}</body></worldbody></mujoco>"""
LEG = """<body pos="0 {y} -0.1"><joint name="{s}1" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
<body><joint name="{s}2" axis="1 0 0"/><geom size="0.02" mass="0.1"/>
<body><joint name="{s}3" axis="0 1 0"/><geom size="0.02" mass="0.5"/>
<body pos="0 0 -0.2"><joint name="{s}4" axis="0 1 0"/><geom size="0.02" mass="0.3"/>
<body pos="0 0 -0.2"><joint name="{s}5" axis="0 1 0"/>
<geom type="box" size="0.08 0.04 0.01" pos="0.02 0 -0.04"/></body></body></body></body></body>"""


@pytest.mark.parametrize("case", ["directory", "long name", "five-joint legs"])
def test_bad_robot_arguments_are_one_line_exit_2(capsys, tmp_path, case):
    if case == "directory":
        arg, needle = str(tmp_path), "it is a folder"
    elif case == "long name":
        arg, needle = "r" * 300 + ".xml", "ROBOT"
    else:
        path = tmp_path / "five.xml"
        legs = LEG.format(y=0.1, s="l") + LEG.format(y=-0.1, s="r")
        path.write_text(FIVE_JOINT_LEGS.format(legs=legs))
        arg, needle = str(path), "left leg has 5 hinge joints"
    code, out, err = run(capsys, "robot", "inspect", arg)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "ROBOT" in lines[0] and needle in lines[0], err
    assert "Traceback" not in err and out == "" and len(lines[0]) < 600


def test_inspect_marks_the_derived_servos_of_torque_motors(capsys, tmp_path):
    six = LEG.replace(
        '<body pos="0 0 -0.2"><joint name="{s}5" axis="0 1 0"/>',
        '<body pos="0 0 -0.2"><joint name="{s}5" axis="0 1 0"/><geom size="0.02" mass="0.1"/>'
        '<body><joint name="{s}6" axis="1 0 0"/>',
    ).replace("</body></body></body></body></body>", "</body></body></body></body></body></body>")
    legs = six.format(y=0.1, s="l") + six.format(y=-0.1, s="r")
    motors = "".join(
        f'<motor joint="{s}{i}" ctrlrange="-40 40"/>' for s in "lr" for i in range(1, 7)
    )
    path = tmp_path / "motors.xml"
    path.write_text(
        FIVE_JOINT_LEGS.format(legs=legs).replace(
            "</mujoco>", f"<actuator>{motors}</actuator></mujoco>"
        )
    )
    code, out, err = run(capsys, "robot", "inspect", str(path), "--json")
    assert code == 0, err
    info = json.loads(out)
    servos = [j["servo"] for leg in info["legs"] for j in leg["joints"]]
    assert {s["source"] for s in servos} == {"derived"} and {s["note"] for s in servos} == {
        "torque motor"
    }
    assert all(s["kind"] == "position" and s["kp"] > 0 and s["torque_limit"] == 40 for s in servos)
    assert info["standing_pose"] == "derived" and info["standing_note"] == "no keyframe"
    code, out, err = run(capsys, "robot", "inspect", str(path))
    assert code == 0 and "derived" in out and "for torque motor" in out
