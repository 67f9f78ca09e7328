"""Benchmark: one tick of the walking controller on command, and a walk on command in MuJoCo.

    python benchmarks/bench_controller.py [--robot op3] [--vx 0.2] [--duration 10] [--repeat 3]

A tick is :meth:`bipedlab.sim.CommandedWalk.step`: the measured state into
:meth:`bipedlab.lipm.WalkingController.step` (DCM feedback, step placement, swing, both legs' IK)
and the servo feedforward (inverse dynamics of the commanded pose). Its time is the wall clock
around that call in the loop, averaged over a walk (best of ``--repeat`` walks); the baseline in
the same run is MuJoCo's own ``mj_step`` over the same control period on the same model, the
cost no controller can go below. The walk's real-time factor is simulated over wall time of
the whole loop (sensing, controller, physics, recording). On a shared machine the wall clock runs
slow by the load (printed): compare the ratio to the baseline, measured in the same run.
Targets: a tick <= 0.5 ms on one core; a walk on command >= 5x real time.
"""

from __future__ import annotations

import argparse
import os
import time

from bipedlab.lipm import get_robot
from bipedlab.sim import load_sim_model, simulate_command_walk
from bipedlab.sim.command_walk import constant_command


def physics_per_tick(sim, control_dt: float, ticks: int = 2000) -> float:
    """Wall time of ``mj_step`` over one control period, s (the robot standing on the floor)."""
    import mujoco

    data = mujoco.MjData(sim.model)
    if sim.model.nkey:
        mujoco.mj_resetDataKeyframe(sim.model, data, 0)
    substeps = max(1, round(control_dt / sim.model.opt.timestep))
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(ticks):
            mujoco.mj_step(sim.model, data, substeps)
        best = min(best, (time.perf_counter() - t0) / ticks)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="op3")
    ap.add_argument("--vx", type=float, default=0.2)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    robot = get_robot(args.robot)
    sim = load_sim_model(robot)
    commands = constant_command(args.vx, 0.0, 0.0, args.duration)
    simulate_command_walk(robot, constant_command(args.vx, 0.0, 0.0, 1.0), sim)  # warm-up
    load = os.getloadavg()[0]
    best = None
    ticks = []
    for _ in range(args.repeat):
        rep = simulate_command_walk(robot, commands, sim)
        ticks.append(rep.controller_tick)
        if best is None or rep.controller_tick < best.controller_tick:
            best = rep
    dt = best.trace.time[1] - best.trace.time[0]
    physics = physics_per_tick(sim, dt)
    tick = best.controller_tick
    print(
        f"load average {load:.1f} before, {os.getloadavg()[0]:.1f} after, on {os.cpu_count()} "
        f"cores; ticks of the {args.repeat} walks: "
        + ", ".join(f"{t * 1e3:.3f}" for t in ticks)
        + " ms"
    )
    print(
        f"{robot.name}: walk on command at {args.vx:g} m/s for {args.duration:g} s "
        f"({'fell' if best.fell else 'no fall'}), control period {dt * 1e3:.1f} ms"
    )
    print(
        f"controller tick (WalkingController.step + feedforward): {tick * 1e3:.3f} ms, "
        f"best of {args.repeat}; target <= 0.5 ms: {'met' if tick <= 5e-4 else 'NOT met'}"
    )
    print(
        f"baseline mj_step over one control period: {physics * 1e3:.3f} ms; "
        f"controller / physics: {tick / physics:.1f}"
    )
    print(
        f"walk real-time factor: {best.real_time_factor:.1f}x; target >= 5x: "
        f"{'met' if best.real_time_factor >= 5 else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
