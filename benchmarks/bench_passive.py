"""Benchmark of the passive-walking core: compiled step map vs solve_ivp, gaits, sweeps, basins.

Run: ``python benchmarks/bench_passive.py [--quick]`` (``--quick`` skips the cold-compile run, which
compiles the kernel from scratch in a subprocess with an empty numba cache). Everything runs on this
machine, in this run; times are the best of several repetitions unless said otherwise. The last line
is ``speedup_vs_solve_ivp: <ratio>`` (``step_map`` per step, kernel vs scipy backend, both at
``rtol = atol = 1e-10``, ratio of CPU times: both run in one thread, and CPU time is the steadier
measure on a shared machine; wall-clock ratios are printed too).

Targets (reported, not asserted): step map >= 200x faster than solve_ivp at equal accuracy
(~10 us/step), gait + eigenvalues <= 1 ms, 100-slope sweep of both families <= 1 s, basin >= 2e5
steps/s on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

PAPER_STATE = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450])
PAPER_GAIN = np.array([-45.03174, 5.17955, 35.86010, -6.32360, 0.67410, 6.00108])
TOL = 1e-10

_JIT_SCRIPT = r"""
import json, time
t0 = time.perf_counter(); c0 = time.process_time()
from bipedlab.passive.dynamics import kernel as K
from bipedlab.passive.models.torso import TorsoWalker
m = TorsoWalker()
m.compiled
t_import = time.perf_counter() - t0
w = K.warm_up(m, variational=True)
print(json.dumps({"import_s": t_import, **w, "total_wall_s": time.perf_counter() - t0,
                  "total_cpu_s": time.process_time() - c0}))
"""


def best_of(fn, repeat: int = 5, number: int = 1) -> tuple[float, float]:
    """Best wall and best CPU time (s) per call of ``fn`` over ``repeat`` tries of ``number`` calls.

    On a shared machine the CPU time of single-threaded code is the steadier of the two.
    """
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(number):
            fn()
        wall = min(wall, (time.perf_counter() - t0) / number)
        cpu = min(cpu, (time.process_time() - c0) / number)
    return wall, cpu


def median_of(fn, repeat: int = 5) -> tuple[float, float]:
    """Median wall and CPU time (s) of ``repeat`` calls."""
    ws, cs = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        ws.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return float(np.median(ws)), float(np.median(cs))


def fmt(t: tuple[float, float], unit: str = "ms") -> str:
    k = {"ms": 1e3, "us": 1e6, "s": 1.0}[unit]
    return f"{t[0] * k:.3g} {unit} wall, {t[1] * k:.3g} {unit} CPU"


def line(name: str, value: str, target: str = "") -> None:
    print(f"{name:<44} {value:<34} {target}")


def jit_times(cold: bool) -> None:
    print("\n== JIT compile and load (subprocesses) ==")
    runs = [("warm (disk cache)", {})]
    if cold:
        runs.insert(0, ("cold (empty numba cache)", {"NUMBA_CACHE_DIR": tempfile.mkdtemp()}))
    # make sure the default cache is populated before the warm measurement
    subprocess.run([sys.executable, "-c", _JIT_SCRIPT], capture_output=True, text=True)
    for label, env in runs:
        out = subprocess.run([sys.executable, "-c", _JIT_SCRIPT], capture_output=True, text=True,
                             env=os.environ | env)
        if out.returncode != 0:
            line(label, "failed: " + out.stderr.strip().splitlines()[-1])
            continue
        d = json.loads(out.stdout.strip().splitlines()[-1])
        line(f"{label}: import + model", f"{d['import_s']:.2f} s")
        line(f"{label}: step kernel (walk_serial)", f"{d['walk_serial']:.2f} s")
        line(f"{label}: variational kernel", f"{d['integrate_variational']:.2f} s")
        line(f"{label}: total", f"{d['total_wall_s']:.2f} s wall, {d['total_cpu_s']:.2f} s CPU")


def per_step(model) -> float:
    from bipedlab.passive.dynamics.hybrid import step_map
    from bipedlab.passive.dynamics.kernel import walk_batch

    print("\n== one step of the torso walker, rtol = atol = 1e-10 ==")
    rng = np.random.default_rng(1)
    V = model.section_basis()
    states = [PAPER_STATE] + [PAPER_STATE + V @ rng.normal(scale=2e-3, size=5) for _ in range(9)]
    diffs = []
    for x in states:
        rk = step_map(model, x, 0.05, rtol=TOL, atol=TOL, backend="kernel")
        rs = step_map(model, x, 0.05, rtol=TOL, atol=TOL, backend="scipy")
        assert not rk.fell and not rs.fell
        diffs.append(float(np.max(np.abs(rk.x - rs.x))))
    X = np.tile(np.array(states), (50, 1))
    n = len(states)
    runs = {
        "scipy": (lambda: [step_map(model, x, 0.05, rtol=TOL, atol=TOL, backend="scipy")
                           for x in states[:4]], 4, 1),
        "kernel": (lambda: [step_map(model, x, 0.05, rtol=TOL, atol=TOL, backend="kernel")
                            for x in states], n, 10),
        "batch": (lambda: walk_batch(model, X, 0.05, 1, rtol=TOL, atol=TOL, parallel=False),
                  len(X), 1),
        "batch12": (lambda: walk_batch(model, X, 0.05, 1, parallel=False), len(X), 1),
    }
    best = {k: (float("inf"), float("inf")) for k in runs}
    for _ in range(6):  # interleaved rounds: a burst of load on the machine hits one round, not all
        for k, (fn, per, number) in runs.items():
            w, c = best_of(fn, repeat=1, number=number)
            best[k] = (min(best[k][0], w / per), min(best[k][1], c / per))
    t_scipy, t_kernel, t_batch, t_batch12 = (best[k] for k in ("scipy", "kernel", "batch", "batch12"))
    line("solve_ivp DOP853 (scipy backend)", fmt(t_scipy, "ms") + " per step")
    line("kernel via step_map()", fmt(t_kernel, "us") + " per step")
    line("kernel batched (no Python per step)", fmt(t_batch, "us") + " per step", "target ~10 us")
    line("kernel batched, rtol = atol = 1e-12", fmt(t_batch12, "us") + " per step")
    line("max |x_kernel - x_solve_ivp| after a step", f"{max(diffs):.2e}")
    line("speedup, step_map() kernel vs scipy", f"{t_scipy[0] / t_kernel[0]:.0f}x wall, "
         f"{t_scipy[1] / t_kernel[1]:.0f}x CPU", "target >= 200x")
    line("speedup, batched kernel vs scipy", f"{t_scipy[0] / t_batch[0]:.0f}x wall, "
         f"{t_scipy[1] / t_batch[1]:.0f}x CPU")
    # the headline: the same call (step_map), CPU time (both single-threaded)
    t_scipy, t_kernel = t_scipy[1], t_kernel[1]
    return t_scipy / t_kernel


def gait_and_eigenvalues(model) -> None:
    from bipedlab.passive.analysis.gaits import find_gait, newton_fixed_point
    from bipedlab.passive.dynamics.variational import floquet_multipliers

    print("\n== gait + eigenvalues at slope 0.05 (from the paper's 5-digit state) ==")
    g = find_gait(model, 0.05, guess=PAPER_STATE)
    x, A = newton_fixed_point(model, PAPER_STATE, 0.05, return_jacobian=True)
    lam = floquet_multipliers(A)
    t_fd = median_of(lambda: find_gait(model, 0.05, guess=PAPER_STATE))
    t_ex = median_of(lambda: floquet_multipliers(
        newton_fixed_point(model, PAPER_STATE, 0.05, return_jacobian=True)[1]))
    t_one = median_of(lambda: floquet_multipliers(newton_fixed_point(model, x, 0.05, return_jacobian=True)[1]))
    line("gaits.find_gait (Newton + dense step + retraction)", fmt(t_fd), "target <= 1 ms")
    line("newton_fixed_point + eigenvalues (variational)", fmt(t_ex))
    line("  the same from the converged state", fmt(t_one))
    line("  largest eigenvalue (paper 68.89246)", f"{lam[0].real:.5f} / {g.eigenvalues[0].real:.5f}")


def sweep(model) -> None:
    from bipedlab.passive.analysis.gaits import newton_fixed_point, scan_gaits
    from bipedlab.passive.dynamics.variational import floquet_multipliers

    print("\n== 100-slope sweep of both families (continuation, exact Jacobians) ==")
    t0 = time.perf_counter()
    gaits = scan_gaits(model, 0.05)
    line("gait scan at slope 0.05 (both families)", f"{time.perf_counter() - t0:.2f} s")
    slopes = 0.05 + 0.0015 * np.arange(1, 101)

    def follow(x0):
        x, x_prev, s, s_prev, n, eig = x0, None, 0.05, None, 0, []
        for s_next in slopes:
            guess = x if x_prev is None else x + (x - x_prev) * (s_next - s) / (s - s_prev)
            xn, A = newton_fixed_point(model, guess, s_next, max_iter=10, return_jacobian=True)
            eig.append(floquet_multipliers(A)[0])
            x_prev, s_prev, x, s, n = x, s, xn, s_next, n + 1
        return n, x, eig

    t0, c0 = time.perf_counter(), time.process_time()
    out = [follow(g.state) for g in gaits]
    dt = (time.perf_counter() - t0, time.process_time() - c0)
    for g, (n, x, eig) in zip(gaits, out):
        line(f"  family T = {g.period:.3f} s at 0.05", f"{n} slopes to {slopes[-1]:.4f} rad, "
             f"|lambda|max {abs(eig[-1]):.3g}")
    line("sweep of both families (200 gaits + eigen)", fmt(dt, "s"), "target <= 1 s")


def basin_throughput(model) -> None:
    from bipedlab.passive.analysis.basins import basin
    from bipedlab.passive.analysis.gaits import newton_fixed_point

    print("\n== basin of the stabilized gait (paper's L), 40x40 grid, 30 steps, rtol 1e-9 ==")
    x_star = newton_fixed_point(model, PAPER_STATE, 0.05, tol=1e-12)
    kw = dict(plane="th3,dth3", span=(0.01, 0.1), grid=(40, 40), steps=30, gain=PAPER_GAIN)
    ncpu = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    for threads in sorted({1, ncpu}):
        c0 = time.process_time()
        r = basin(model, 0.05, x_star, threads=threads, **kw)
        cpu = time.process_time() - c0
        line(f"  {threads} thread(s)", f"{r.steps_per_second:,.0f} steps/s wall "
             f"({r.steps_integrated} steps in {r.elapsed:.2f} s; {cpu / r.steps_integrated * 1e6:.0f}"
             " us CPU/step)", "target >= 2e5 on 2 cores" if threads > 1 else "")
    line("  converged / points", f"{int(r.converged.sum())} / {r.steps.size}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="skip the cold-compile subprocess")
    args = ap.parse_args()
    import numba
    import scipy

    from bipedlab.passive.dynamics.kernel import warm_up
    from bipedlab.passive.models.torso import TorsoWalker

    ncpu = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"bench_passive: python {sys.version.split()[0]}, numpy {np.__version__}, scipy "
          f"{scipy.__version__}, numba {numba.__version__}, {ncpu} CPUs, load average "
          f"{load[0]:.2f} (timings on a shared machine vary with it)")
    jit_times(cold=not args.quick)
    model = TorsoWalker()
    warm_up(model, variational=True)
    ratio = per_step(model)
    gait_and_eigenvalues(model)
    sweep(model)
    basin_throughput(model)
    print(f"\nspeedup_vs_solve_ivp: {ratio:.1f}")


if __name__ == "__main__":
    main()
