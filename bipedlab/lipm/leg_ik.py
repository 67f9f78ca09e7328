"""Kinematics of any 6-joint leg read from a model file: forward kinematics, its analytic Jacobian and
a Newton (Levenberg-Marquardt) inverse kinematics, vectorized over all the poses of a walk.

A leg is a chain of six revolute joints from the pelvis to the foot, described at the zero pose in
the pelvis frame by each joint's axis w_i (unit) and a point a_i on it, and by the sole point s0 (the
foot frame is the pelvis frame at the zero pose). With the product of exponentials (Brockett 1984),

    g(q) = exp(xi_1 q_1) ... exp(xi_6 q_6) g0,    exp(xi_i q) x = a_i + R(w_i, q) (x - a_i),

so the sole sits at p(q) = g(q) s0 with orientation R(q) = R(w_1, q_1) ... R(w_6, q_6) R_s (R_s: the
sole frame at the zero pose, the identity for a level sole). Joint i's
current axis is w'_i = R(w_1, q_1) ... R(w_{i-1}, q_{i-1}) w_i through the moved point a'_i, and the
geometric Jacobian of the sole pose (velocity of the sole point, angular velocity) is

    J_i = [ w'_i x (p - a'_i) ;  w'_i ].

The inverse kinematics solves e(q) = (p* - p(q), log(R* R(q)^T)) = 0 by damped Newton steps
dq = (J^T J + lambda^2 I)^-1 J^T e from a seed (the closed form of the nearest canonical leg, see
:func:`bipedlab.lipm.kinematics.solve_leg_ik`). Near a solution the damping is negligible against
J^T J and the convergence is quadratic, so 1e-12 m is reached in a few iterations.

Why hand-written and not mink (differential IK on MuJoCo, a QP per step): a walk needs the IK of
thousands of poses to 1e-9 m; Newton on this 6x6 Jacobian converges quadratically and runs all poses
of a walk as one batch of numpy 6x6 solves, with no MuJoCo data per pose and no extra dependency,
while a velocity-level QP converges linearly, one pose at a time. mink's strength, stacks of tasks
and inequality constraints over a whole body, is not needed for one leg with one pose target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.lipm import _chain_step

POSITION_TOL = 1e-11
"""Sole position error at which Newton stops, m."""

ANGLE_TOL = 1e-11
"""Sole orientation error at which Newton stops, rad."""

MAX_ITERATIONS = 50
"""Newton iterations before a pose is declared out of reach."""

_DAMPING = 1e-6  # lambda, in m or rad: keeps a step bounded at a singular (straight) knee
_MAX_STEP = 0.5  # rad: largest joint change of one step, so that far seeds do not overshoot
_EYE6 = np.eye(6)

CONVERGED = 3e-3
"""Error (m or rad) below which one Newton step of :class:`ChainSolver` is taken as converged: the
error after it is of the order of its square."""


IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
"""The identity rotation as nested tuples (a level sole's :attr:`LegChain.sole_rotation`)."""


@dataclass(frozen=True)
class LegChain:
    """One leg at its zero pose, in the pelvis frame (x forward, y left, z up).

    Attributes
    ----------
    joint_names : tuple[str, ...]
        The six joints from the pelvis to the foot.
    anchors : tuple[tuple[float, float, float], ...]
        A point on each joint axis, m.
    axes : tuple[tuple[float, float, float], ...]
        Each joint's unit axis: a joint angle q turns the links below by q about it.
    sole : tuple[float, float, float]
        The sole point (the ankle's projection on the sole plane), m.
    foot_body : str
        The model's body that carries the sole ("" for a generated robot).
    sole_rotation : tuple[tuple[float, float, float], ...]
        The sole frame at the zero pose: its x, y, z axes as the columns of a rotation matrix in the
        pelvis frame (z up along the sole's normal); the identity for a sole that is level when
        the legs are at zero (most models; the Berkeley Humanoid's are pitched 10 deg).
    """

    joint_names: tuple[str, ...]
    anchors: tuple[tuple[float, float, float], ...]
    axes: tuple[tuple[float, float, float], ...]
    sole: tuple[float, float, float]
    foot_body: str = ""
    sole_rotation: tuple[tuple[float, float, float], ...] = IDENTITY

    @property
    def anchor_array(self) -> np.ndarray:
        """(6, 3) joint anchors, m."""
        return np.asarray(self.anchors, dtype=float)

    @property
    def axis_array(self) -> np.ndarray:
        """(6, 3) unit joint axes."""
        return np.asarray(self.axes, dtype=float)

    @property
    def sole_matrix(self) -> np.ndarray:
        """(3, 3) :attr:`sole_rotation` as an array."""
        return np.asarray(self.sole_rotation, dtype=float)


def rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: rotations by ``angle`` about the unit ``axis``.

    Parameters
    ----------
    axis : numpy.ndarray
        (3,) unit axis.
    angle : numpy.ndarray
        (n,) angles, rad, right-handed about ``axis``.

    Returns
    -------
    numpy.ndarray
        (n, 3, 3) rotation matrices.
    """
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def rotation_matrices(vectors) -> np.ndarray:
    """Rotations given as axis times angle (the inverse of :func:`rotation_error`'s vector).

    Parameters
    ----------
    vectors : array_like
        (n, 3) rotation vectors, rad.

    Returns
    -------
    numpy.ndarray
        (n, 3, 3) rotation matrices.
    """
    v = np.asarray(vectors, dtype=float).reshape(-1, 3)
    angle = np.linalg.norm(v, axis=1)
    axis = v / np.maximum(angle, 1e-300)[:, None]
    k = np.zeros((len(v), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k -= np.swapaxes(k, 1, 2)
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def chain_fk(chain: LegChain, q, *, jacobian: bool = False):
    """Sole pose of ``chain`` at joint angles ``q`` (product of exponentials, module docstring).

    Parameters
    ----------
    chain : LegChain
        The leg at its zero pose.
    q : array_like
        (n, 6) or (6,) joint angles, rad, in the chain's (the model's) convention.
    jacobian : bool
        Also return the geometric Jacobian.

    Returns
    -------
    position : numpy.ndarray
        (n, 3) sole point in the pelvis frame, m.
    rotation : numpy.ndarray
        (n, 3, 3) sole orientation (the sole frame's axes in the pelvis frame).
    jac : numpy.ndarray
        With ``jacobian``: (n, 6, 6) d(sole velocity, angular velocity) / dq, m/rad and rad/rad.
    """
    q = np.asarray(q, dtype=float).reshape(-1, 6)
    n = len(q)
    anchors, axes = chain.anchor_array, chain.axis_array
    rot = np.broadcast_to(np.eye(3), (n, 3, 3))
    trans = np.zeros((n, 3))  # g = (rot, trans): x -> rot x + trans
    cur_axes = np.empty((n, 6, 3))
    cur_anchors = np.empty((n, 6, 3))
    for i in range(6):
        cur_axes[:, i] = rot @ axes[i]
        cur_anchors[:, i] = rot @ anchors[i] + trans
        r_i = rotations(axes[i], q[:, i])
        # g <- g exp(xi_i q_i), exp(xi q) x = R x + (a - R a)
        trans = trans + np.einsum("nij,nj->ni", rot, anchors[i] - r_i @ anchors[i])
        rot = rot @ r_i
    pos = rot @ np.asarray(chain.sole, dtype=float) + trans
    rot = rot @ chain.sole_matrix
    if not jacobian:
        return pos, rot
    jac = np.empty((n, 6, 6))
    jac[:, :3, :] = np.cross(cur_axes, pos[:, None, :] - cur_anchors).transpose(0, 2, 1)
    jac[:, 3:, :] = cur_axes.transpose(0, 2, 1)
    return pos, rot, jac


def chain_transforms(chain: LegChain, q) -> tuple[np.ndarray, np.ndarray]:
    """Partial products g_k = exp(xi_1 q_1) ... exp(xi_k q_k), k = 0 .. 6, at angles ``q``.

    A point x fixed to link k (g_0: the pelvis, g_6: the foot) is at ``rot[:, k] @ x + trans[:, k]``.

    Parameters
    ----------
    chain : LegChain
        The leg at its zero pose.
    q : array_like
        (n, 6) or (6,) joint angles, rad.

    Returns
    -------
    rot : numpy.ndarray
        (n, 7, 3, 3) rotations.
    trans : numpy.ndarray
        (n, 7, 3) translations, pelvis frame, m.
    """
    q = np.asarray(q, dtype=float).reshape(-1, 6)
    n = len(q)
    rots = np.empty((n, 7, 3, 3))
    trans = np.zeros((n, 7, 3))
    rots[:, 0] = np.eye(3)
    for i, (a, w) in enumerate(zip(chain.anchor_array, chain.axis_array)):
        r_i = rotations(w, q[:, i])
        trans[:, i + 1] = trans[:, i] + np.einsum("nij,nj->ni", rots[:, i], a - r_i @ a)
        rots[:, i + 1] = rots[:, i] @ r_i
    return rots, trans


def rotation_error(target: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The rotation vector of ``target @ rot^T``: zero when the two orientations agree.

    Parameters
    ----------
    target, rot : numpy.ndarray
        (n, 3, 3) rotation matrices in the same frame.

    Returns
    -------
    numpy.ndarray
        (n, 3) axis times angle, rad, in that frame; the angle is in [0, pi].
    """
    d = target @ np.swapaxes(rot, -1, -2)
    v = 0.5 * np.stack(
        [d[:, 2, 1] - d[:, 1, 2], d[:, 0, 2] - d[:, 2, 0], d[:, 1, 0] - d[:, 0, 1]], -1
    )
    sin = np.linalg.norm(v, axis=1)
    cos = 0.5 * (np.trace(d, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(sin, cos)
    scale = np.where(sin > 1e-12, angle / np.maximum(sin, 1e-300), 1.0)
    return v * scale[:, None]


def solve_chain_ik(chain: LegChain, position, rotation, seed) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles putting the sole of ``chain`` at the given poses (damped Newton, all at once).

    Parameters
    ----------
    chain : LegChain
    position : array_like
        (n, 3) sole points in the pelvis frame, m.
    rotation : array_like
        (n, 3, 3) sole orientations.
    seed : array_like
        (n, 6) starting joint angles, rad.

    Returns
    -------
    q : numpy.ndarray
        (n, 6) joint angles, rad.
    residual : numpy.ndarray
        (n,) remaining error max(|position error| / m, |angle error| / rad): below the tolerances
        (:data:`POSITION_TOL`) where the pose was reached, larger where it is out of reach.
    """
    target_p = np.asarray(position, dtype=float).reshape(-1, 3)
    target_r = np.broadcast_to(np.asarray(rotation, dtype=float), (len(target_p), 3, 3))
    q = np.array(seed, dtype=float).reshape(-1, 6)
    active = np.arange(len(q))
    residual = np.full(len(q), np.inf)
    eye = _DAMPING**2 * np.eye(6)
    for _ in range(MAX_ITERATIONS):
        if not len(active):
            break
        pos, rot, jac = chain_fk(chain, q[active], jacobian=True)
        err = np.concatenate([target_p[active] - pos, rotation_error(target_r[active], rot)], 1)
        res = np.maximum(
            np.abs(err[:, :3]).max(1) / POSITION_TOL, np.abs(err[:, 3:]).max(1) / ANGLE_TOL
        )
        residual[active] = np.maximum(np.abs(err[:, :3]).max(1), np.abs(err[:, 3:]).max(1))
        done = res <= 1.0
        active, jac, err = active[~done], jac[~done], err[~done]
        if not len(active):
            break
        jt = np.swapaxes(jac, 1, 2)
        step = np.linalg.solve(jt @ jac + eye, (jt @ err[:, :, None]))[:, :, 0]
        biggest = np.abs(step).max(1, keepdims=True)
        q[active] += step * np.minimum(1.0, _MAX_STEP / np.maximum(biggest, 1e-300))
    if len(active):  # the last step's error
        pos, rot = chain_fk(chain, q[active])
        err = np.concatenate([target_p[active] - pos, rotation_error(target_r[active], rot)], 1)
        residual[active] = np.maximum(np.abs(err[:, :3]).max(1), np.abs(err[:, 3:]).max(1))
    return q, residual


def _damped_step(jac: np.ndarray, err: np.ndarray, max_step: float) -> list[float]:
    """The damped least-squares step ``(J^T J + lambda^2 I)^-1 J^T e`` (``jac``: J^T, a joint a
    row), scaled so that no joint moves by more than ``max_step``."""
    step = np.linalg.solve(jac @ jac.T + _DAMPING**2 * _EYE6, jac @ err)
    biggest = float(np.abs(step).max())
    if biggest > max_step:
        step *= max_step / biggest
    return step.tolist()


class ChainSolver:
    """The same Newton IK for one pose at a time, warm-started from the last solution: the leg IK of
    a control loop.

    A control tick asks for a pose next to the last one, so one or two Newton steps from the last
    angles reach it. Each step is the module's damped Newton step, and keeps the angles within the
    joint limits (a target beyond them is reached as closely as they allow). The step runs compiled
    (:mod:`bipedlab.lipm._chain_step`: heyoka, one function for every chain, 10-20x faster) where
    heyoka is available, else in Python floats on the chain's constants (numpy's per-call cost on
    3-vectors is larger than the arithmetic here); the two agree to rounding.

    Parameters
    ----------
    chain : LegChain
    lower, upper : sequence of float
        The six joints' limits, rad.
    seed : sequence of float
        The starting angles, rad.
    compiled : bool, optional
        Whether the step runs compiled; default: where heyoka is available (not switched off by
        ``BIPEDLAB_BACKEND=scipy``). True where it is not is a :class:`ParameterError`.
    """

    def __init__(self, chain: LegChain, lower, upper, seed, *, compiled: bool | None = None):
        self.axes = [tuple(map(float, w)) for w in chain.axes]
        self.anchors = [tuple(map(float, a)) for a in chain.anchors]
        # Rodrigues: R(w, q) = cos q I + sin q [w]x + (1 - cos q) w w^T, its parts per joint
        self._outer = [[[wi * wj for wj in w] for wi in w] for w in self.axes]
        self.sole = tuple(map(float, chain.sole))
        self.sole_rot = tuple(tuple(map(float, r)) for r in chain.sole_rotation)
        self.lower = [float(v) for v in lower]
        self.upper = [float(v) for v in upper]
        self.q = [float(v) for v in seed]
        self.residual = math.inf
        if compiled is None:
            compiled = _chain_step.available()
        elif compiled and not _chain_step.available():
            raise ParameterError("compiled", True, "False where heyoka is not available")
        self.compiled = bool(compiled)
        if self.compiled:
            self._cfunc = _chain_step.newton_step()
            pars = np.zeros(_chain_step.N_PARAMS)
            pars[_chain_step.AXES] = np.ravel(self.axes)
            pars[_chain_step.ANCHORS] = np.ravel(self.anchors)
            pars[_chain_step.SOLE] = self.sole
            pars[_chain_step.SOLE_ROTATION] = np.ravel(self.sole_rot)
            pars[_chain_step.LOWER] = self.lower
            pars[_chain_step.UPPER] = self.upper
            pars[_chain_step.DAMPING] = _DAMPING
            self._pars = pars
            self._target_p = pars[_chain_step.TARGET_POSITION]
            self._target_r = pars[_chain_step.TARGET_ROTATION].reshape(3, 3)
            self._q_in = np.zeros(6)
            self._out = np.zeros(_chain_step.N_OUTPUTS)
            self.step = self.compiled_step
        else:
            self.step = self.python_step

    def fk(self, q):
        """Sole point (3,), sole rotation (3 rows of 3) and the Jacobian columns (6 of 6) at
        ``q``, as floats."""
        R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        t = [0.0, 0.0, 0.0]
        axes, points = [], []
        for (wx, wy, wz), (ax, ay, az), outer, qi in zip(self.axes, self.anchors, self._outer, q):
            axes.append(
                (
                    R[0][0] * wx + R[0][1] * wy + R[0][2] * wz,
                    R[1][0] * wx + R[1][1] * wy + R[1][2] * wz,
                    R[2][0] * wx + R[2][1] * wy + R[2][2] * wz,
                )
            )
            points.append(
                (
                    R[0][0] * ax + R[0][1] * ay + R[0][2] * az + t[0],
                    R[1][0] * ax + R[1][1] * ay + R[1][2] * az + t[1],
                    R[2][0] * ax + R[2][1] * ay + R[2][2] * az + t[2],
                )
            )
            c, s = math.cos(qi), math.sin(qi)
            v = 1.0 - c
            ri = (
                (c + v * outer[0][0], v * outer[0][1] - s * wz, v * outer[0][2] + s * wy),
                (v * outer[1][0] + s * wz, c + v * outer[1][1], v * outer[1][2] - s * wx),
                (v * outer[2][0] - s * wy, v * outer[2][1] + s * wx, c + v * outer[2][2]),
            )
            # g <- g exp(xi q): translation += R (a - R_i a), rotation = R R_i
            da = (
                ax - (ri[0][0] * ax + ri[0][1] * ay + ri[0][2] * az),
                ay - (ri[1][0] * ax + ri[1][1] * ay + ri[1][2] * az),
                az - (ri[2][0] * ax + ri[2][1] * ay + ri[2][2] * az),
            )
            for r in range(3):
                row = R[r]
                t[r] += row[0] * da[0] + row[1] * da[1] + row[2] * da[2]
                R[r] = [row[0] * ri[0][k] + row[1] * ri[1][k] + row[2] * ri[2][k] for k in range(3)]
        sx, sy, sz = self.sole
        p = [R[r][0] * sx + R[r][1] * sy + R[r][2] * sz + t[r] for r in range(3)]
        S = self.sole_rot
        rot = [[sum(R[r][k] * S[k][c] for k in range(3)) for c in range(3)] for r in range(3)]
        cols = []
        for (wx, wy, wz), (ax, ay, az) in zip(axes, points):
            dx, dy, dz = p[0] - ax, p[1] - ay, p[2] - az
            cols.append((wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx, wx, wy, wz))
        return p, rot, cols

    def joint_points(self, q) -> list[tuple[float, float, float]]:
        """The six joints' anchors moved by ``q`` (the pelvis frame), m."""
        R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        t = [0.0, 0.0, 0.0]
        out = []
        for (wx, wy, wz), (ax, ay, az), outer, qi in zip(self.axes, self.anchors, self._outer, q):
            out.append(tuple(R[r][0] * ax + R[r][1] * ay + R[r][2] * az + t[r] for r in range(3)))
            c, s = math.cos(qi), math.sin(qi)
            v = 1.0 - c
            ri = (
                (c + v * outer[0][0], v * outer[0][1] - s * wz, v * outer[0][2] + s * wy),
                (v * outer[1][0] + s * wz, c + v * outer[1][1], v * outer[1][2] - s * wx),
                (v * outer[2][0] - s * wy, v * outer[2][1] + s * wx, c + v * outer[2][2]),
            )
            a = (ax, ay, az)
            da = [a[r] - (ri[r][0] * ax + ri[r][1] * ay + ri[r][2] * az) for r in range(3)]
            for r in range(3):
                row = R[r]
                t[r] += row[0] * da[0] + row[1] * da[1] + row[2] * da[2]
                R[r] = [row[0] * ri[0][j] + row[1] * ri[1][j] + row[2] * ri[2][j] for j in range(3)]
        return out

    def python_step(self, q, position, rotation, max_step: float, tol: float):
        """One damped Newton step from ``q`` in Python floats: (the new angles, the error at ``q``).

        The error is ``max |e|`` (m or rad) of the sole's position error and the rotation vector of
        ``rotation @ R(q)^T``; at or below ``tol`` the step is not taken (``q`` is returned). Joints
        at a limit and pushed past it (by the gradient ``J^T e``) stay out of the step, which solves
        ``(J^T J + lambda^2 I) dq = J^T e`` and is scaled so that no joint moves by more than
        ``max_step`` (rad). Joints it takes past a limit go to the limit, and the others are solved
        again for the error that remains: a clamped Newton step would leave the joints that are
        free where the full step put them, off the optimum, and can cycle about a target out of
        reach. Last, the angles are clamped to the limits.
        """
        p, rot, cols = self.fk(q)
        e = [position[0] - p[0], position[1] - p[1], position[2] - p[2]]
        # the rotation vector of target R^T: the skew part, scaled to the angle from the trace
        d = [
            [
                rotation[r][0] * rot[c][0] + rotation[r][1] * rot[c][1] + rotation[r][2] * rot[c][2]
                for c in range(3)
            ]
            for r in range(3)
        ]
        vx, vy, vz = (
            0.5 * (d[2][1] - d[1][2]),
            0.5 * (d[0][2] - d[2][0]),
            0.5 * (d[1][0] - d[0][1]),
        )
        sin = math.sqrt(vx * vx + vy * vy + vz * vz)
        if sin > 1e-12:
            scale = math.atan2(sin, 0.5 * (d[0][0] + d[1][1] + d[2][2] - 1.0)) / sin
            vx, vy, vz = vx * scale, vy * scale, vz * scale
        e += [vx, vy, vz]
        residual = max(abs(v) for v in e)
        if residual <= tol:
            return q, residual
        jac = np.array(cols)  # rows: the joints' columns of J
        err = np.array(e)
        grad = (jac @ err).tolist()
        for j, (qj, g, lo, hi) in enumerate(zip(q, grad, self.lower, self.upper)):
            if (qj <= lo and g < 0) or (qj >= hi and g > 0):
                jac[j] = 0.0
        new_q = [qi + di for qi, di in zip(q, _damped_step(jac, err, max_step))]
        # joints the step takes past a limit go to it; the others solve for what remains
        crossing = [
            j
            for j, (x, lo, hi) in enumerate(zip(new_q, self.lower, self.upper))
            if x < lo or x > hi
        ]
        if crossing:
            for j in crossing:
                to_limit = min(max(new_q[j], self.lower[j]), self.upper[j]) - q[j]
                err -= to_limit * jac[j]
                jac[j] = 0.0
                new_q[j] = q[j] + to_limit
            for j, d in enumerate(_damped_step(jac, err, max_step)):
                if j not in crossing:
                    new_q[j] = q[j] + d
        new_q = [min(max(x, lo), hi) for x, lo, hi in zip(new_q, self.lower, self.upper)]
        return new_q, residual

    def compiled_step(self, q, position, rotation, max_step: float, tol: float):
        """:meth:`python_step`, compiled (:mod:`bipedlab.lipm._chain_step`); the step is computed
        also where the error is below ``tol`` (and ``q`` returned)."""
        self._q_in[:] = q
        self._target_p[:] = position
        self._target_r[:] = rotation
        self._pars[_chain_step.MAX_STEP] = max_step
        self._cfunc(self._q_in, pars=self._pars, outputs=self._out)
        *new_q, residual = self._out.tolist()
        return (q if residual <= tol else new_q), residual

    def solve(
        self,
        position,
        rotation,
        tol: float = 1e-9,
        iterations: int = 10,
        max_step: float = _MAX_STEP,
        converged: float = CONVERGED,
    ):
        """Angles (6 floats) putting the sole at ``position`` (3,) with ``rotation`` (3x3), from the
        last solution; :attr:`residual` is then the error before the last step (m or rad, the
        larger).

        A step from an error below ``converged`` (Newton's: the next error is of its square;
        :data:`CONVERGED` by default, 0 for a residual of the final angles) is taken as the solution
        without another evaluation: a control tick's target moves little, so
        one forward kinematics and one 6x6 solve a tick is the usual cost. No joint moves by more
        than ``max_step`` (rad) in one step, and a joint at its limit is left out of the next step,
        so that a target out of reach is approached along the joints that can still move rather
        than through the null space of those that cannot.
        """
        q = self.q
        previous, stalled = math.inf, 0
        for _ in range(iterations):
            new_q, self.residual = self.step(q, position, rotation, max_step, tol)
            if self.residual <= tol:
                break
            # a joint limit that holds the foot off its target: the error stops shrinking
            stalled = stalled + 1 if self.residual > 0.9 * previous else 0
            if stalled >= 3:
                break
            previous = self.residual
            q = new_q
            if self.residual <= converged:
                break
        self.q = q
        return q


__all__ = [
    "ANGLE_TOL",
    "CONVERGED",
    "ChainSolver",
    "MAX_ITERATIONS",
    "POSITION_TOL",
    "LegChain",
    "chain_fk",
    "chain_transforms",
    "rotation_error",
    "rotation_matrices",
    "rotations",
    "solve_chain_ik",
]
