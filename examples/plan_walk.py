"""Plan the paper-002 demo walk on the AF10, write it as CSV and draw it (3D-LIPM pattern).

    python examples/plan_walk.py [OUT_DIR]

T_s 0.34 s, step length 0.2 m, step width 0.05 m, CoM height 0.3 m and 2.8 m of path, from
standing to standing: the footsteps, CoM, ZMP, swing feet and all 12 leg joint angles at 100 Hz.
Writes ``walk.csv`` and the figures (top view, CoM/ZMP, joint angles) into OUT_DIR (default:
``$BIPEDLAB_EXAMPLES_OUT``, else a new temporary folder).
"""

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from bipedlab.lipm import WalkPattern, get_robot, plan_walk
from bipedlab.viz.lipm_plots import plot_pattern


def out_dir() -> Path:
    """The folder this example writes into: argv[1], $BIPEDLAB_EXAMPLES_OUT or a new temp folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("BIPEDLAB_EXAMPLES_OUT")
    path = Path(given) if given else Path(tempfile.mkdtemp(prefix="bipedlab-example-"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def main() -> None:
    out = out_dir()
    robot = get_robot("af10")
    pattern = plan_walk(robot, distance=2.8)  # the robot's defaults are the paper's demo gait
    csv = pattern.to_csv(out / "walk.csv")
    again = WalkPattern.from_csv(csv)  # a plan round-trips through its file
    figures = plot_pattern(pattern, out, robot)
    print(
        f"steps {pattern.n_steps}, duration {pattern.duration:.2f} s "
        f"(walking {pattern.walk_duration:.2f} s), distance {pattern.distance:.3f} m"
    )
    print(
        f"final |v| {np.linalg.norm(pattern.final_com_velocity):.2e} m/s, "
        f"max joint speed {pattern.max_joint_speed:.2f} rad/s"
    )
    print(
        f"CSV round trip: max joint-angle difference "
        f"{np.abs(again.joint_angles - pattern.joint_angles).max():.1e} rad"
    )
    print("wrote", csv, *figures)


if __name__ == "__main__":
    main()
