"""Benchmark: trials per minute of a gait search with 2 workers against 1 (bipedlab.sim.gait_search).

    python benchmarks/bench_tune.py [--robot af10] [--trials 8] [--duration 2] [--rounds 2]

Each round runs two fresh studies of the same settings in one SQLite file, one with ``workers=1``
(the trials in this process: the best one-worker baseline, no process to start) and one with
``workers=2`` (a pool of two spawned processes), alternately so that a change in the machine's load
hits both. Only ``walking.dcm_gain`` is searched (within its small range every trial walks to the
end and comes to rest: trials of equal work, so the ratio measures the parallel machinery, not the
luck of which trials fell early). Two rates per study: *steady*, completed trials over the time from
the first trial's start to the last one's end as the storage records them, and *wall*, over the
whole call (process start-up included); and the CPU time of a trial's walk in each (what the
parallel machinery adds per trial: on a machine whose cores are busy with other work the wall-clock
ratio says more about that work than about the workers). Target: steady ratio >= 1.7 on 2 free
cores.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import optuna

from bipedlab.sim import tune


def rates(result, wall: float, url: str) -> tuple[float, float, float]:
    """Trials per minute, steady (storage timestamps) and over the wall-clock call, and the mean
    CPU time of a trial's walk (s, in the process that ran it)."""
    trials = [
        t for t in optuna.load_study(study_name=result.study, storage=url).get_trials()
        if t.state.name == "COMPLETE"
    ]
    first = min(t.datetime_start for t in trials)
    last = max(t.datetime_complete for t in trials)
    span = (last - first).total_seconds()
    cpu = sum(t.user_attrs["cpu_seconds"] for t in trials) / len(trials)
    return 60.0 * len(trials) / span, 60.0 * len(trials) / wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="af10")
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at the start")
    folder = tempfile.mkdtemp(prefix="bench_tune_")
    url = f"sqlite:///{folder}/bench.db"
    rows = []
    for r in range(args.rounds):
        for workers in (1, 2):
            start = time.perf_counter()
            result = tune(
                args.robot, url, "forward", args.trials, f"round{r}-workers{workers}", workers,
                duration=args.duration, pushes=0, params=["walking.dcm_gain"], seed=r,
            )
            wall = time.perf_counter() - start
            steady, overall, cpu = rates(result, wall, url)
            rows.append((r, workers, steady, overall, wall, cpu))
            print(f"round {r}, {workers} worker(s): {steady:6.1f} trials/min steady, "
                  f"{overall:6.1f} over the call ({wall:.1f} s), {cpu:.2f} s CPU a trial, "
                  f"load {os.getloadavg()[0]:.2f}")
    for r in range(args.rounds):
        one = next(x for x in rows if x[0] == r and x[1] == 1)
        two = next(x for x in rows if x[0] == r and x[1] == 2)
        print(f"round {r}: 2 workers / 1 = {two[2] / one[2]:.2f}x steady, "
              f"{two[3] / one[3]:.2f}x over the call; CPU a trial {two[5] / one[5]:.2f}x")


if __name__ == "__main__":
    main()
