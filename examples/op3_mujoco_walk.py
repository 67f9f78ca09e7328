"""Plan a short walk for the ROBOTIS OP3 and walk it in MuJoCo with feedback (extra ``sim``).

    python examples/op3_mujoco_walk.py [OUT_DIR]

Needs ``pip install bipedlab[sim]`` and the OP3's MJCF (``$BIPEDLAB_OP3_XML``, the repository's
``../shared/models/robotis_op3/scene.xml``, or the ``mujoco-menagerie`` package). Plans 0.5 m with
the gait of its profile (:func:`bipedlab.lipm.robot_profile`), walks its footsteps with the walking
controller, prints the measured metrics and writes them to ``op3_walk.json`` in OUT_DIR
(default: ``$BIPEDLAB_EXAMPLES_OUT``, else a new temporary folder). Without MuJoCo or the model
it prints why on one line and exits with code 2.
"""

import json
import os
import sys
import tempfile
from pathlib import Path

from bipedlab.errors import BipedlabError
from bipedlab.lipm import get_robot, plan_walk, robot_profile
from bipedlab.sim import load_sim_model, simulate_walk


def out_dir() -> Path:
    """The folder this example writes into: argv[1], $BIPEDLAB_EXAMPLES_OUT or a new temp folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("BIPEDLAB_EXAMPLES_OUT")
    path = Path(given) if given else Path(tempfile.mkdtemp(prefix="bipedlab-example-"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def main() -> None:
    out = out_dir()
    try:
        op3 = get_robot("op3")
        model = load_sim_model(op3)
    except BipedlabError as exc:  # no mujoco, or no OP3 model on this machine
        sys.exit(f"error: {exc}")
    profile = robot_profile(op3)  # what the OP3 walks with: its shipped profile over the rules
    robot = profile.with_gait(op3)
    pattern = plan_walk(robot, distance=0.5)
    report = simulate_walk(pattern, robot, model, feedback=True, profile=profile)
    print(
        f"fell: {report.fell}; distance {report.distance:.3f} m of "
        f"{report.planned_distance:.3f} m in {report.duration:.2f} s"
    )
    print(
        f"lateral drift {report.lateral_drift:+.3f} m, heading error "
        f"{report.heading_error_deg:+.2f} deg, max tilt {report.max_tilt_deg:.2f} deg"
    )
    print(
        f"CoP tracking RMS {report.cop_tracking_rms * 1000:.1f} mm, "
        f"real-time factor {report.real_time_factor:.1f}"
    )
    path = out / "op3_walk.json"
    path.write_text(json.dumps(report.summary(), indent=2, default=float))
    print("wrote", path)


if __name__ == "__main__":
    main()
