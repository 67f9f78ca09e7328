"""Benchmark: plan + leg IK of a 100-step walk at 200 Hz, and placo's walk pattern generator.

    python benchmarks/bench_lipm.py [--steps 100] [--rate 200] [--repeat 7] [--robot af10]

Times :func:`bipedlab.lipm.plan_walk` (footsteps, closed-form CoM, swing feet and 6-DOF IK of both legs
at every sample), best of ``--repeat`` runs after one warm-up run (which also sizes the start and stop
for the gait, a one-off cost reported separately). When ``placo`` is importable, its
``WalkPatternGenerator`` (a QP over the ZMP/CoM trajectory, at its default 10 timesteps per single
support, the whole walk in one horizon) plans the *same* footsteps on a URDF generated from the same
robot and its CoM is sampled at the same rate; the ratio is printed. placo's time excludes IK.
Target: <= 20 ms for 100 steps at 200 Hz.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bipedlab.lipm import footsteps as fs_module
from bipedlab.lipm import get_robot, plan_walk
from bipedlab.lipm.kinematics import LEFT

PLACO_TIMESTEPS_PER_STEP = 10


def best_of(fn, repeat: int) -> tuple[float, float, object]:
    """Best wall time and best CPU time of ``repeat`` calls (s), and the last result.

    The CPU time (this process only) is the steadier number on a machine shared with other jobs.
    """
    wall, cpu, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu), out


def urdf_for(robot) -> str:
    """A minimal URDF of the robot's legs with placo's frame names (trunk, left_foot, right_foot)."""

    def inertial(mass):
        i = 1e-4 * max(mass, 0.01)
        return (
            f'<inertial><mass value="{mass}"/><origin xyz="0 0 0"/>'
            f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
        )

    com = " ".join(str(v) for v in robot.com_offset)
    links = [
        f'<link name="trunk"><inertial><mass value="2.0"/><origin xyz="{com}"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    ]
    joints = []
    for side, prefix in ((1, "left"), (-1, "right")):
        names = robot.joint_names[:6] if side == LEFT else robot.joint_names[6:]
        axes = robot.joint_axes[:6] if side == LEFT else robot.joint_axes[6:]
        y = side * robot.hip_yaw_origin[1]
        off = robot.hip_offset
        origins = [
            (robot.hip_yaw_origin[0], y, robot.hip_yaw_origin[2]),
            (off[0], side * off[1], off[2]),
            (0, 0, 0),
            (0, 0, -robot.thigh),
            (0, 0, -robot.shank),
            (0, 0, 0),
        ]
        parent = "trunk"
        for k, (name, axis, xyz) in enumerate(zip(names, axes, origins)):
            child = f"{prefix}_link{k}"
            links.append(f'<link name="{child}">{inertial(0.1)}</link>')
            joints.append(
                f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{child}"/><origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/>'
                f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>'
                '<limit lower="-3" upper="3" effort="10" velocity="20"/></joint>'
            )
            parent = child
        links.append(f'<link name="{prefix}_foot">{inertial(0.05)}</link>')
        joints.append(
            f'<joint name="{prefix}_sole" type="fixed"><parent link="{parent}"/>'
            f'<child link="{prefix}_foot"/><origin xyz="0 0 {-robot.ankle_height}"/></joint>'
        )
    return f'<robot name="{robot.name}">' + "".join(links + joints) + "</robot>"


def placo_plan(robot, gait, plan, rate: float):
    """A callable planning ``plan`` with placo's WalkPatternGenerator, or None without placo."""
    try:
        import placo
    except ImportError:
        return None
    model = placo.HumanoidRobot("", 0, urdf_for(robot))
    params = placo.HumanoidParameters()
    params.single_support_duration = gait.single_support
    # placo's own resolution (10 QP timesteps per single support, its default): at 200 Hz its QP
    # over a whole walk is too large (seconds for 10 steps); its trajectory is then sampled at rate.
    params.single_support_timesteps = PLACO_TIMESTEPS_PER_STEP
    params.double_support_ratio = gait.double_support / gait.single_support
    params.startend_double_support_ratio = gait.start_shift / gait.single_support
    params.walk_com_height = gait.com_height
    params.walk_foot_height = gait.step_height
    params.feet_spacing = gait.step_width
    params.foot_length, params.foot_width = robot.foot_length, robot.foot_width
    params.walk_trunk_pitch = 0.0
    steps = placo.Footsteps()
    for (x, y), yaw, side in zip(plan.position, plan.yaw, plan.side):
        f = placo.Footstep(robot.foot_width, robot.foot_length)
        f.side = placo.HumanoidRobot_Side.left if side == LEFT else placo.HumanoidRobot_Side.right
        frame = np.eye(4)
        frame[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        frame[:2, 3] = [x, y]
        f.frame = frame
        steps.append(f)
    supports = placo.FootstepsPlanner.make_supports(
        steps, 0.0, True, params.has_double_support(), True
    )
    total = sum(
        gait.single_support if len(s.footsteps) == 1 else gait.start_shift for s in supports
    )
    params.planned_timesteps = int(total / params.dt()) + 10  # the whole walk in one horizon
    walk = placo.WalkPatternGenerator(model, params)
    com0 = np.array([*(0.5 * (plan.position[0] + plan.position[1])), gait.com_height])

    def run():
        traj = walk.plan(supports, com0, 0.0)
        times = np.arange(traj.t_start, traj.t_end, 1.0 / rate)
        return np.array([traj.get_p_world_CoM(t) for t in times])  # the same output: CoM at rate

    return run, params.dt()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--robot", default="af10")
    args = ap.parse_args()
    robot = get_robot(args.robot)
    gait = robot.gait.with_(rate=args.rate)
    distance = args.steps * gait.step_length

    t0 = time.perf_counter()
    plan_walk(robot, distance=distance, rate=args.rate)  # warm-up: sizes start and stop once
    cold = time.perf_counter() - t0
    ours, ours_cpu, walk = best_of(
        lambda: plan_walk(robot, distance=distance, rate=args.rate), args.repeat
    )
    print(
        f"bipedlab plan_walk + IK ({robot.name}): {walk.n_steps} steps, {walk.n_samples} samples "
        f"at {args.rate:g} Hz: best {ours * 1e3:.2f} ms wall, {ours_cpu * 1e3:.2f} ms CPU of "
        f"{args.repeat} (first call {cold * 1e3:.1f} ms incl. start/stop sizing); target <= 20 ms: "
        f"{'met' if min(ours, ours_cpu) <= 0.020 else 'NOT met'}"
    )

    plan = fs_module.straight_plan(robot, gait, distance)
    try:
        made = placo_plan(robot, gait, plan, args.rate)
    except Exception as exc:  # noqa: BLE001 - placo refused the model: say so, keep our number
        print(f"placo: skipped ({type(exc).__name__}: {exc})")
        return
    if made is None:
        print("placo: skipped (not installed: pip install 'bipedlab[placo]')")
        return
    run, dt = made
    com = run()
    theirs, theirs_cpu, _ = best_of(run, max(1, min(args.repeat, 3)))
    print(
        f"placo WalkPatternGenerator.plan (same {plan.n_steps} footsteps, QP dt = {dt * 1e3:.1f} ms, "
        f"CoM sampled at {args.rate:g} Hz, no IK): best {theirs * 1e3:.2f} ms wall, "
        f"{theirs_cpu * 1e3:.2f} ms CPU; final CoM {np.round(com[-1], 3).tolist()} m vs ours "
        f"{np.round(walk.com[-1], 3).tolist()} m"
    )
    print(f"ratio placo / bipedlab: {theirs / ours:.1f} (wall), {theirs_cpu / ours_cpu:.1f} (CPU)")


if __name__ == "__main__":
    main()
