"""One Newton step of :class:`bipedlab.lipm.leg_ik.ChainSolver`, compiled by heyoka (LLVM).

The step of a control loop's leg IK is ~1000 floating-point operations on 6-vectors and 6x6
matrices (forward kinematics, Jacobian, two damped least-squares solves): in Python floats it costs
0.1-0.3 ms, in numpy more (a call per 3-vector). heyoka compiles it from its expression graph into
one native function (``heyoka.cfunc``): ~1 us of arithmetic behind heyoka's call overhead, ~10 us a
step in all, 10-20x less. The chain's constants, its limits, the target and the step's settings are
the function's runtime parameters, so one compilation serves every chain of every robot; it is made
once per process (:func:`newton_step`, ~0.2 s) and heyoka's own disk cache (``~/.cache/heyoka``)
keeps the machine code between processes.

The step is exactly :meth:`~bipedlab.lipm.leg_ik.ChainSolver.python_step` (its branches as
``select``), in the same order of operations where it matters (the Rodrigues terms, the error),
except the 6x6 solves: an unrolled Cholesky factorisation (the damped normal matrix
``J^T J + lambda^2 I`` is symmetric positive definite) in place of LAPACK's pivoted LU; the two
agree to rounding times the square of the Jacobian's condition number.

Where heyoka cannot be imported, or ``BIPEDLAB_BACKEND=scipy`` switches it off (as for the passive
dynamics), :func:`newton_step` is None and the solver runs its Python step.
"""

from __future__ import annotations

import os
from functools import lru_cache

# layout of the parameter vector (ChainSolver fills it once per chain, the target every solve)
AXES = slice(0, 18)  # the six unit axes, joint by joint (x, y, z)
ANCHORS = slice(18, 36)  # a point on each axis, m
SOLE = slice(36, 39)  # the sole point, m
SOLE_ROTATION = slice(39, 48)  # the sole frame at the zero pose, row-major
LOWER = slice(48, 54)  # joint limits, rad
UPPER = slice(54, 60)
DAMPING = 60  # lambda of the damped least squares, m or rad
MAX_STEP = 61  # the largest joint change of one step, rad
TARGET_POSITION = slice(62, 65)  # m
TARGET_ROTATION = slice(65, 74)  # row-major
N_PARAMS = 74
N_OUTPUTS = 7  # the new angles (6), then the residual before the step


def available() -> bool:
    """Whether the compiled step can be used: heyoka importable, not switched off by
    ``BIPEDLAB_BACKEND=scipy``."""
    if os.environ.get("BIPEDLAB_BACKEND", "").strip().lower() == "scipy":
        return False
    try:
        import heyoka  # noqa: F401
    except ImportError:
        return False
    return True


@lru_cache(maxsize=1)
def newton_step():
    """The compiled step, or None where it is not :func:`available`.

    Returns
    -------
    heyoka.cfunc or None
        Called as ``f(q, pars=p, outputs=out)`` with ``q`` (6,) the joint angles (rad), ``p``
        (:data:`N_PARAMS`,) laid out as this module's slices, ``out`` (:data:`N_OUTPUTS`,): the
        angles after the step, then ``max |e|`` (m or rad) of the sole's error at ``q``.
    """
    if not available():
        return None
    import heyoka as hy

    outputs, q = _step_expressions(hy)
    return hy.cfunc(outputs, q)


def _step_expressions(hy):
    """The step as heyoka expressions: (outputs, the joint variables)."""
    q = hy.make_vars(*(f"q{i}" for i in range(6)))
    par = [hy.par[i] for i in range(N_PARAMS)]
    axes = [par[AXES][3 * i : 3 * i + 3] for i in range(6)]
    anchors = [par[ANCHORS][3 * i : 3 * i + 3] for i in range(6)]
    sole = par[SOLE]
    srot = [par[SOLE_ROTATION][3 * r : 3 * r + 3] for r in range(3)]
    lower, upper = par[LOWER], par[UPPER]
    target_p = par[TARGET_POSITION]
    target_r = [par[TARGET_ROTATION][3 * r : 3 * r + 3] for r in range(3)]
    one, zero = hy.expression(1.0), hy.expression(0.0)

    def absolute(x):
        return hy.select(hy.lt(x, 0.0), -x, x)

    def larger(a, b):  # Python's max(a, b): a unless b > a
        return hy.select(hy.gt(b, a), b, a)

    # forward kinematics, product of exponentials (leg_ik's module docstring)
    R = [[one, zero, zero], [zero, one, zero], [zero, zero, one]]
    t = [zero, zero, zero]
    cur_axes, cur_points = [], []
    for (wx, wy, wz), a, qi in zip(axes, anchors, q):
        w = (wx, wy, wz)
        cur_axes.append([R[r][0] * wx + R[r][1] * wy + R[r][2] * wz for r in range(3)])
        cur_points.append(
            [R[r][0] * a[0] + R[r][1] * a[1] + R[r][2] * a[2] + t[r] for r in range(3)]
        )
        c, s = hy.cos(qi), hy.sin(qi)
        v = 1.0 - c
        outer = [[w[i] * w[j] for j in range(3)] for i in range(3)]
        ri = (
            (c + v * outer[0][0], v * outer[0][1] - s * wz, v * outer[0][2] + s * wy),
            (v * outer[1][0] + s * wz, c + v * outer[1][1], v * outer[1][2] - s * wx),
            (v * outer[2][0] - s * wy, v * outer[2][1] + s * wx, c + v * outer[2][2]),
        )
        da = [a[r] - (ri[r][0] * a[0] + ri[r][1] * a[1] + ri[r][2] * a[2]) for r in range(3)]
        t = [t[r] + (R[r][0] * da[0] + R[r][1] * da[1] + R[r][2] * da[2]) for r in range(3)]
        R = [
            [R[r][0] * ri[0][k] + R[r][1] * ri[1][k] + R[r][2] * ri[2][k] for k in range(3)]
            for r in range(3)
        ]
    p = [R[r][0] * sole[0] + R[r][1] * sole[1] + R[r][2] * sole[2] + t[r] for r in range(3)]
    rot = [
        [R[r][0] * srot[0][c] + R[r][1] * srot[1][c] + R[r][2] * srot[2][c] for c in range(3)]
        for r in range(3)
    ]
    cols = []  # the Jacobian's columns: (w' x (p - a'), w')
    for (wx, wy, wz), a in zip(cur_axes, cur_points):
        dx, dy, dz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
        cols.append([wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx, wx, wy, wz])

    # the error: position, and the rotation vector of target rot^T (skew part, angle from trace)
    e = [target_p[i] - p[i] for i in range(3)]
    d = [
        [
            target_r[r][0] * rot[c][0] + target_r[r][1] * rot[c][1] + target_r[r][2] * rot[c][2]
            for c in range(3)
        ]
        for r in range(3)
    ]
    vx, vy, vz = 0.5 * (d[2][1] - d[1][2]), 0.5 * (d[0][2] - d[2][0]), 0.5 * (d[1][0] - d[0][1])
    sin = hy.sqrt(vx * vx + vy * vy + vz * vz)
    cos = 0.5 * (d[0][0] + d[1][1] + d[2][2] - 1.0)
    scale = hy.select(hy.gt(sin, 1e-12), hy.atan2(sin, cos) / sin, one)
    e += [vx * scale, vy * scale, vz * scale]
    residual = absolute(e[0])
    for x in e[1:]:
        residual = larger(residual, absolute(x))

    def dot(u, w):
        out = u[0] * w[0]
        for k in range(1, len(u)):
            out = out + u[k] * w[k]
        return out

    # joints at a limit and pushed past it (by the gradient J^T e) stay out of the step
    for j in range(6):
        g = dot(cols[j], e)
        blocked = hy.logical_or(
            [
                hy.logical_and([hy.lte(q[j], lower[j]), hy.lt(g, 0.0)]),
                hy.logical_and([hy.gte(q[j], upper[j]), hy.gt(g, 0.0)]),
            ]
        )
        keep = hy.select(blocked, zero, one)
        cols[j] = [keep * x for x in cols[j]]
    lam2 = par[DAMPING] * par[DAMPING]

    def damped_step(cols, err):
        """(J^T J + lambda^2 I) step = J^T e by Cholesky, unrolled (the matrix is SPD), then
        scaled so that no joint moves by more than max_step."""
        A = [
            [dot(cols[i], cols[j]) + (lam2 if i == j else 0.0) for j in range(i + 1)]
            for i in range(6)
        ]
        b = [dot(cols[i], err) for i in range(6)]
        L = [[None] * 6 for _ in range(6)]
        for j in range(6):
            s = A[j][j]
            for k in range(j):
                s = s - L[j][k] * L[j][k]
            L[j][j] = hy.sqrt(s)
            for i in range(j + 1, 6):
                s = A[i][j]
                for k in range(j):
                    s = s - L[i][k] * L[j][k]
                L[i][j] = s / L[j][j]
        y = []
        for i in range(6):
            s = b[i]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y.append(s / L[i][i])
        step = [None] * 6
        for i in reversed(range(6)):
            s = y[i]
            for k in range(i + 1, 6):
                s = s - L[k][i] * step[k]
            step[i] = s / L[i][i]
        biggest = absolute(step[0])
        for x in step[1:]:
            biggest = larger(biggest, absolute(x))
        factor = hy.select(hy.gt(biggest, par[MAX_STEP]), par[MAX_STEP] / biggest, one)
        return [x * factor for x in step]

    def clamp(x, j):  # min(max(x, lower), upper)
        x = hy.select(hy.gt(lower[j], x), lower[j], x)
        return hy.select(hy.lt(upper[j], x), upper[j], x)

    first = [q[j] + d for j, d in enumerate(damped_step(cols, e))]
    # joints the step takes past a limit go to it; the others solve for what remains
    crossing = [
        hy.logical_or([hy.lt(x, lower[j]), hy.gt(x, upper[j])]) for j, x in enumerate(first)
    ]
    to_limit = [
        hy.select(c, clamp(x, j) - q[j], zero) for j, (c, x) in enumerate(zip(crossing, first))
    ]
    rest = list(e)
    for j in range(6):
        rest = [r - to_limit[j] * x for r, x in zip(rest, cols[j])]
    free = [[hy.select(c, zero, x) for x in col] for c, col in zip(crossing, cols)]
    second = [q[j] + d for j, d in enumerate(damped_step(free, rest))]
    any_crossing = hy.logical_or(crossing)
    new_q = []
    for j in range(6):
        x = hy.select(crossing[j], q[j] + to_limit[j], second[j])
        new_q.append(clamp(hy.select(any_crossing, x, first[j]), j))
    return new_q + [residual], list(q)
