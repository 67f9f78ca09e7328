"""Checks every robot read from a model file must pass, shared by the generated and the dev robots."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from bipedlab.lipm.kinematics import LEFT, RIGHT, leg_fk, solve_leg_ik
from bipedlab.lipm.leg_ik import ChainSolver


def reachable_poses(robot, side: int, n: int, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sole poses from random joint angles around the standing pose: each joint within 30 % of its
    range (at most 0.5 rad) of zero, the knee flexed 0.3-1.4 rad from straight.

    Returns the angles and the poses FK gives (positions, rotations)."""
    sl = slice(0, 6) if side == LEFT else slice(6, 12)
    lo, hi = np.asarray(robot.joint_lower[sl]), np.asarray(robot.joint_upper[sl])
    q = rng.uniform(np.maximum(0.3 * lo, -0.5), np.minimum(0.3 * hi, 0.5), (n, 6))
    k = robot.role_index("knee")
    straight = robot.knee_straight[0 if side == LEFT else 1]
    q[:, k] = straight + robot.joint_signs[sl][k] * rng.uniform(0.3, 1.4, n)
    pos, rot = leg_fk(robot, side, q)
    return q, pos, rot


def ik_round_trip(robot, n: int = 200, seed: int = 5) -> tuple[float, float, float]:
    """Largest sole position error (m), orientation error and joint difference (rad) of IK then
    FK over random reachable poses of both legs."""
    rng = np.random.default_rng(seed)
    worst = [0.0, 0.0, 0.0]
    for side in (LEFT, RIGHT):
        q, pos, rot = reachable_poses(robot, side, n, rng)
        q2 = solve_leg_ik(robot, side, pos, rot, check_limits=False)
        p2, r2 = leg_fk(robot, side, q2)
        worst = [
            max(worst[0], float(np.abs(p2 - pos).max())),
            max(worst[1], float(np.abs(r2 - rot).max())),
            max(worst[2], float(np.abs(q2 - q).max())),
        ]
    return tuple(worst)


def chain_solvers_agree(robot, n: int = 60, seed: int = 7) -> tuple[float, float]:
    """Largest joint and residual difference (rad; m or rad) between the compiled and the Python
    :class:`ChainSolver` of both legs, warm-started through ``n`` random reachable poses as a
    control loop calls them (the compiled step must be available)."""
    rng = np.random.default_rng(seed)
    worst = [0.0, 0.0]
    for side, chain in zip((LEFT, RIGHT), robot.chains):
        sl = slice(0, 6) if side == LEFT else slice(6, 12)
        q, pos, rot = reachable_poses(robot, side, n, rng)
        solvers = [
            ChainSolver(chain, robot.joint_lower[sl], robot.joint_upper[sl], q[0], compiled=c)
            for c in (True, False)
        ]
        for p, r in zip(pos, rot):
            a, b = (s.solve(tuple(p), tuple(map(tuple, r)), iterations=6) for s in solvers)
            worst[0] = max(worst[0], float(np.abs(np.subtract(a, b)).max()))
            worst[1] = max(worst[1], abs(solvers[0].residual - solvers[1].residual))
    return tuple(worst)


def hold_standing(sim, seconds: float) -> dict:
    """Start in ``sim.standing_qpos`` and hold ``sim.standing_ctrl`` for ``seconds``: the smallest
    CoM height over the start's, the largest torso tilt (deg), and whether both soles touch the
    floor at the end. The lead's engine replaces this loop; it is the least a robot must survive."""
    model = sim.model
    data = mujoco.MjData(model)
    data.qpos[:] = sim.standing_qpos
    data.ctrl[:] = sim.standing_ctrl
    mujoco.mj_forward(model, data)
    start = float(data.subtree_com[sim.torso_body][2])
    lowest, tilt = start, 0.0
    every = max(1, int(round(0.02 / model.opt.timestep)))
    for k in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
        if k % every == 0:
            lowest = min(lowest, float(data.subtree_com[sim.torso_body][2]))
            up = float(np.clip(data.xmat[sim.torso_body][8], -1.0, 1.0))
            tilt = max(tilt, math.degrees(math.acos(up)))
    touching = [False, False]
    for c in data.contact[: data.ncon]:
        for side, geoms in enumerate(sim.foot_geoms):
            pair = {int(c.geom1), int(c.geom2)}
            if sim.floor_geom in pair and pair & geoms:
                touching[side] = True
    return {"com_ratio": lowest / start, "tilt_deg": tilt, "soles_down": all(touching)}


def stood(result: dict) -> bool:
    """The robot stood: CoM within 5 % of its start height, torso within 10 deg, both soles down."""
    return result["com_ratio"] > 0.95 and result["tilt_deg"] < 10.0 and result["soles_down"]


__all__ = ["LEFT", "RIGHT", "hold_standing", "ik_round_trip", "reachable_poses", "stood"]
