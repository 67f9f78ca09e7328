"""Benchmark of the passive-walking core: heyoka step map vs the best scipy variant, batches, gaits,
sweeps, basins over processes, the kneed walker (phases with their own fields), compile and CLI
times.

Run: ``python benchmarks/bench_passive.py [--quick] [--full-basin]`` (``--quick`` skips the
cold-cache subprocesses; ``--full-basin`` times the 400 x 400 x 30 basin itself instead of
extrapolating from a 120 x 120 one).
The baseline is the best scipy variant: ``solve_ivp`` DOP853 with a scalar-``math`` right-hand side
(generated ``mass_matrix``/``bias`` and a closed-form 3x3 solve by Cramer's rule), at
``rtol = atol = 1e-10`` like the heyoka step map. Times are the best of several interleaved rounds
(wall and CPU; on a shared machine CPU time is the steadier one). The last line is
``speedup_vs_solve_ivp: N`` = best scipy variant per step / ``step_map`` per call (CPU).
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
NCPU = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def best_of(fn, repeat: int = 5, number: int = 1) -> tuple[float, float]:
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(number):
            fn()
        wall = min(wall, (time.perf_counter() - t0) / number)
        cpu = min(cpu, (time.process_time() - c0) / number)
    return wall, cpu


def fmt(t: tuple[float, float], unit: str = "ms") -> str:
    k = {"ms": 1e3, "us": 1e6, "s": 1.0}[unit]
    return f"{t[0] * k:.3g} {unit} wall, {t[1] * k:.3g} {unit} CPU"


def line(name: str, value: str, target: str = "") -> None:
    print(f"{name:<46} {value:<40} {target}")


def scipy_best_variant(model):
    """One step with solve_ivp DOP853 and a scalar-math right-hand side (the fastest scipy form)."""
    from scipy.integrate import solve_ivp

    mc, p = model.compiled, model.p
    M = np.empty((3, 3))
    h = np.empty(3)

    def f(t, x):
        mc.mass_matrix(x[:3], p, M)
        mc.bias(x[:3], x[3:], p, h)
        a, b, c = M[0]
        d, e, g = M[1]
        k, l, m = M[2]
        det = a * (e * m - g * l) - b * (d * m - g * k) + c * (d * l - e * k)
        r0, r1, r2 = -h[0], -h[1], -h[2]
        q0 = (r0 * (e * m - g * l) - b * (r1 * m - g * r2) + c * (r1 * l - e * r2)) / det
        q1 = (a * (r1 * m - g * r2) - r0 * (d * m - g * k) + c * (d * r2 - r1 * k)) / det
        q2 = (a * (e * r2 - r1 * l) - b * (d * r2 - r1 * k) + r0 * (d * l - e * k)) / det
        return [x[3], x[4], x[5], q0, q1, q2]

    def mid(t, x):
        return x[0] - x[1]

    def heel(t, x):
        return x[0] + x[1] - 0.1

    mid.terminal = heel.terminal = True
    mid.direction = heel.direction = 1

    def step(x):
        s1 = solve_ivp(f, (0, 5), x, method="DOP853", rtol=TOL, atol=TOL, events=[mid])
        s2 = solve_ivp(
            f, (s1.t[-1], 5), s1.y[:, -1], method="DOP853", rtol=TOL, atol=TOL, events=[heel]
        )
        return model.impact(s2.y[:, -1])

    return step


def per_step(model) -> float:
    from bipedlab.passive.analysis.gaits import newton_fixed_point
    from bipedlab.passive.dynamics import step_map, walk_batch

    print("\n== one step of the torso walker, rtol = atol = 1e-10 ==")
    rng = np.random.default_rng(1)
    V = model.section_basis()
    states = [PAPER_STATE] + [PAPER_STATE + V @ rng.normal(scale=2e-3, size=5) for _ in range(9)]
    sc = scipy_best_variant(model)
    diffs = [
        float(np.max(np.abs(step_map(model, x, 0.05, rtol=TOL, atol=TOL).x - sc(x))))
        for x in states
    ]
    # the batch walks the stabilized gait (the paper's L), so that every row walks every step
    x_star = newton_fixed_point(model, PAPER_STATE, 0.05, tol=1e-12)
    X = np.tile(np.array([x_star + (x - PAPER_STATE) for x in states]), (16, 1))
    kw = dict(gain=PAPER_GAIN, x_ref=x_star, rtol=TOL, atol=TOL, threads=1)
    w = walk_batch(model, X, 0.05, 5, **kw)
    walked = int(w.steps.sum() + np.count_nonzero(w.codes))  # falls: a partial step each
    runs = {
        "scipy": (lambda: [sc(x) for x in states[:3]], 3, 1),
        "step_map": (
            lambda: [step_map(model, x, 0.05, rtol=TOL, atol=TOL) for x in states],
            10,
            10,
        ),
        "batch": (lambda: walk_batch(model, X, 0.05, 5, **kw), walked, 1),
    }
    best = {k: (float("inf"), float("inf")) for k in runs}
    for _ in range(5):
        for k, (fn, per, number) in runs.items():
            w, c = best_of(fn, repeat=1, number=number)
            best[k] = (min(best[k][0], w / per), min(best[k][1], c / per))
    line("best scipy variant (solve_ivp DOP853, math rhs)", fmt(best["scipy"], "ms") + " per step")
    line("step_map (heyoka), one call from Python", fmt(best["step_map"], "us"), "target <= 20 us")
    line(
        f"walk_batch, per step per core (1 thread, {walked} steps)",
        fmt(best["batch"], "us"),
        "target <= 8 us",
    )
    line("max |x_heyoka - x_scipy| after a step", f"{max(diffs):.2e}")
    line(
        "speedup step_map / batch vs scipy (CPU)",
        f"{best['scipy'][1] / best['step_map'][1]:.0f}x"
        f" / {best['scipy'][1] / best['batch'][1]:.0f}x",
        "targets >= 120x / >= 300x",
    )
    return best["scipy"][1] / best["step_map"][1]


def gait_and_eigenvalues(model) -> None:
    from bipedlab.passive.analysis.gaits import find_gait, newton_fixed_point
    from bipedlab.passive.dynamics import floquet_multipliers

    print("\n== gait + eigenvalues at slope 0.05 (from the paper's 5-digit state) ==")
    find_gait(model, 0.05, guess=PAPER_STATE)
    t_ex = best_of(
        lambda: floquet_multipliers(
            newton_fixed_point(model, PAPER_STATE, 0.05, return_jacobian=True)[1]
        )
    )
    t_fg = best_of(lambda: find_gait(model, 0.05, guess=PAPER_STATE))
    lam = floquet_multipliers(newton_fixed_point(model, PAPER_STATE, 0.05, return_jacobian=True)[1])
    line("newton_fixed_point + eigenvalues", fmt(t_ex), "target <= 0.5 ms")
    line("find_gait (Newton + dense step + analysis)", fmt(t_fg))
    line("  largest eigenvalue (paper 68.89246)", f"{lam[0].real:.5f}")


def sweep(model) -> None:
    from bipedlab.passive.analysis.gaits import newton_fixed_point, scan_gaits
    from bipedlab.passive.dynamics import floquet_multipliers

    print("\n== 100-slope sweep of both families (exact Jacobians) ==")
    gaits = scan_gaits(model, 0.05)
    slopes = 0.05 + 0.0015 * np.arange(1, 101)

    def follow(x0):
        x, x_prev, s, s_prev = x0, None, 0.05, None
        for s_next in slopes:
            guess = x if x_prev is None else x + (x - x_prev) * (s_next - s) / (s - s_prev)
            xn, A = newton_fixed_point(model, guess, s_next, max_iter=10, return_jacobian=True)
            floquet_multipliers(A)
            x_prev, s_prev, x, s = x, s, xn, s_next
        return x

    t0, c0 = time.perf_counter(), time.process_time()
    for g in gaits:
        follow(g.state)
    line(
        f"sweep of {len(gaits)} families x 100 slopes",
        fmt((time.perf_counter() - t0, time.process_time() - c0), "s"),
    )


def _timed_tile(spec, t):
    """A basin tile and the CPU time (s) its worker process spent on it."""
    from bipedlab.passive.analysis.basins import compute_tile

    c0 = time.process_time()
    res = compute_tile(spec, t)
    return res, time.process_time() - c0


def basin_throughput(model, full: bool) -> None:
    from bipedlab.passive.analysis import distributed
    from bipedlab.passive.analysis.basins import basin, make_spec
    from bipedlab.passive.analysis.gaits import newton_fixed_point

    print(f"\n== basin of the stabilized gait (paper's L), 30 steps, rtol 1e-9, {NCPU} cores ==")
    x_star = newton_fixed_point(model, PAPER_STATE, 0.05, tol=1e-12)
    kw = dict(plane="th3,dth3", span=(0.01, 0.1), steps=30, gain=PAPER_GAIN)
    basin(model, 0.05, x_star, grid=(40, 40), workers=NCPU, tile_size=400, **kw)  # the pool up
    for workers, n in sorted({(1, 60), (NCPU, 120)}):
        c0 = time.process_time()
        r = basin(model, 0.05, x_star, grid=(n, n), workers=workers, **kw)
        cpu = time.process_time() - c0
        line(
            f"  {workers} process(es), {n}x{n} grid",
            f"{r.steps_per_second:,.0f} steps/s wall"
            + (f" ({cpu / r.steps_integrated * 1e6:.1f} us CPU/step)" if workers == 1 else ""),
            f"target >= 2.5e5 on {NCPU} cores" if workers > 1 else "",
        )
    rate = r.steps_per_second
    per_point = r.steps_integrated / r.steps.size
    # what the workers' own CPU time says they can do on free cores (the wall rate above counts
    # whatever else shares them)
    spec = make_spec(model, 0.05, x_star, grid=(120, 120), **kw)
    out = distributed.run_tasks(_timed_tile, [(spec, t) for t in range(spec.n_tiles)], workers=NCPU)
    steps = sum(int(res["steps"].sum() + (res["codes"] != 0).sum()) for res, _ in out)
    us = sum(c for _, c in out) / steps * 1e6
    line(
        f"  per process, CPU time ({NCPU} processes)",
        f"{us:.1f} us/step: {NCPU / us * 1e6:,.0f} steps/s on {NCPU} free cores",
    )
    line(
        "  400x400x30 basin (extrapolated)",
        f"{400 * 400 * per_point / rate:.1f} s wall at the rate above, "
        f"{400 * 400 * per_point * us * 1e-6 / NCPU:.1f} s on free cores"
        if rate > 0
        else "n/a",
        "target <= 20 s",
    )
    if full:
        r = basin(model, 0.05, x_star, grid=(400, 400), workers=NCPU, **kw)
        line(
            f"  400x400x30 basin, {NCPU} processes",
            f"{r.elapsed:.1f} s wall ({r.steps_per_second:,.0f} steps/s)",
            "target <= 20 s",
        )


def kneed_walker() -> None:
    from bipedlab.passive.analysis.orbits import newton_fixed_point
    from bipedlab.passive.dynamics import step_jacobian
    from bipedlab.passive.models import load_model

    print("\n== the kneed walker (specs/kneed.toml): phases with their own vector fields ==")
    m = load_model("kneed")
    x = newton_fixed_point(m, np.array([-0.188, 0.289, 0.289, 1.11, 0.057, 0.057]), 0.0504)
    ex = step_jacobian(m, x, 0.0504)
    fd = step_jacobian(m, x, 0.0504, backend="scipy")
    line(
        "exact Jacobian vs central differences (scipy)",
        f"max |diff| / max |A| = {np.max(np.abs(ex.A - fd.A)) / np.max(np.abs(fd.A)):.1e}",
    )
    t_ex = best_of(lambda: step_jacobian(m, x, 0.0504), repeat=5)
    t_fd = best_of(lambda: step_jacobian(m, x, 0.0504, backend="scipy"), repeat=2)
    line("step + exact Jacobian (heyoka)", fmt(t_ex), f"scipy differences: {fmt(t_fd)}")


_COMPILE = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
from bipedlab.passive.dynamics import step_map, step_jacobian, walk_batch
from bipedlab.passive.models import TorsoWalker
x = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.6045])
m = TorsoWalker(); t = {}
s = time.perf_counter(); step_map(m, x, 0.05); t["step_map"] = time.perf_counter() - s
s = time.perf_counter(); step_jacobian(m, x, 0.05); t["variational"] = time.perf_counter() - s
s = time.perf_counter(); walk_batch(m, x[None], 0.05, 1); t["batch"] = time.perf_counter() - s
t["total"] = time.perf_counter() - t0
print(json.dumps(t))
"""


def compile_and_cli(cold: bool) -> None:
    print("\n== compile (subprocess) and `bipedlab passive gait --json` wall time ==")
    runs = [("warm", {})]
    if cold:
        runs.insert(0, ("cold", {"BIPEDLAB_CACHE": tempfile.mkdtemp()}))
    subprocess.run([sys.executable, "-c", _COMPILE], capture_output=True, text=True)
    for label, env in runs:
        out = subprocess.run(
            [sys.executable, "-c", _COMPILE], capture_output=True, text=True, env=os.environ | env
        )
        if out.returncode:
            line(f"compile {label}", "failed: " + out.stderr.strip().splitlines()[-1])
            continue
        d = json.loads(out.stdout.strip().splitlines()[-1])
        line(
            f"compile {label}: step / variational / batch",
            f"{d['step_map']:.2f} / {d['variational']:.2f} / {d['batch']:.2f} s",
            f"total {d['total']:.2f} s",
        )
    for label, env in ([("cold", {"BIPEDLAB_CACHE": tempfile.mkdtemp()})] if cold else []) + [
        ("warm", {})
    ]:
        dt = cli_wall(["passive", "gait", "--json"], env)
        line(
            f"passive gait --json, {label} cache",
            f"{dt:.2f} s",
            "target <= 3 s" if label == "cold" else "target <= 1 s",
        )
    # the kneed walker, warm, against the torso walker, interleaved: the best of three each
    kneed = "kneed"
    cli_wall(["passive", "gait", "--model", kneed, "--json"], {})
    walls = {"torso": [], "kneed": []}
    for _ in range(3):
        walls["torso"].append(cli_wall(["passive", "gait", "--model", "torso", "--json"], {}))
        walls["kneed"].append(cli_wall(["passive", "gait", "--model", kneed, "--json"], {}))
    t_t, t_k = min(walls["torso"]), min(walls["kneed"])
    line(
        "passive gait --model kneed / torso, warm",
        f"{t_k:.2f} s / {t_t:.2f} s = {t_k / t_t:.2f}x",
        "target <= 1.5x",
    )


def cli_wall(args: list[str], env: dict) -> float:
    """Wall time (s) of ``python -m bipedlab ARGS``; it must succeed."""
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "bipedlab", *args],
        capture_output=True,
        text=True,
        env=os.environ | env,
    )
    if out.returncode:
        raise SystemExit(f"bipedlab {' '.join(args)} failed: {out.stderr.strip()}")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="skip the cold-cache subprocesses")
    ap.add_argument(
        "--full-basin", action="store_true", help="time the 400x400x30 basin itself (~20 s)"
    )
    args = ap.parse_args()
    import heyoka
    import scipy

    from bipedlab.passive.dynamics import step_jacobian, walk_batch
    from bipedlab.passive.models import TorsoWalker

    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(
        f"bench_passive: python {sys.version.split()[0]}, numpy {np.__version__}, scipy "
        f"{scipy.__version__}, heyoka {heyoka.__version__}, {NCPU} CPUs, load average "
        f"{load[0]:.2f} (timings on a shared machine vary with it)"
    )
    compile_and_cli(cold=not args.quick)
    model = TorsoWalker()
    step_jacobian(model, PAPER_STATE, 0.05)
    walk_batch(model, PAPER_STATE[None], 0.05, 1)
    ratio = per_step(model)
    gait_and_eigenvalues(model)
    sweep(model)
    basin_throughput(model, args.full_basin)
    kneed_walker()
    print(f"\nspeedup_vs_solve_ivp: {ratio:.1f}")


if __name__ == "__main__":
    main()
