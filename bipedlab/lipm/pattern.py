"""The walking pattern: CoM, ZMP, feet and joint angles sampled at a control rate (paper 002).

:func:`plan_walk` is the whole pipeline: gait parameters -> footstep plan -> support phases -> CoM in
closed form (eqs. 11-15) -> swing feet -> leg IK (eqs. 5-8 and the 6-DOF solver) -> :class:`WalkPattern`.

The CoM. During single support the ZMP is the support ankle (zero ankle torque, eq. 10) and the CoM
follows eqs. 11-12; steps are joined without any jump in position or velocity. Steady straight steps
are exactly the paper's primitive (eq. 13), because the footstep plan sizes the start and the stop for
that (:mod:`bipedlab.lipm.footsteps`). What the paper leaves open, and what we chose:

* start from standing: a double-support *start shift* (``GaitDefaults.start_shift``) in which the ZMP moves
  linearly from a point between the feet onto the first stance ankle; that point is solved so that the
  CoM, at rest between the feet at t = 0, arrives on the trajectory that stays bounded over the whole
  walk (its DCM is integrated backward from the end, :func:`bipedlab.lipm.pendulum.solve_chain`);
* double support between steps (``GaitDefaults.double_support``, 0 for the paper's instantaneous exchange):
  the ZMP moves linearly from ankle to ankle, for which the closed form still holds;
* stop: after the capture step and the closing step the ZMP returns linearly to between the feet
  (``GaitDefaults.stop_shift``) and stays there while the CoM settles (``GaitDefaults.settle``);
* the swing foot moves from its previous footprint to its next one during single support, with a
  minimum-jerk profile horizontally and in yaw and a lift h 64 s^3 (1 - s)^3 (s = phase fraction):
  zero velocity and acceleration at lift-off and touch-down, height h at mid-swing;
* the pelvis is level, its yaw the mean of the feet's, its origin ``com - Rz(yaw) Robot.com_offset``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bipedlab._io import atomic_path, check_owned, first_line_is
from bipedlab.errors import ParameterError, PlanError, UnreachableError, check_range
from bipedlab.lipm.footsteps import (
    DOUBLE,
    FootstepPlan,
    SupportPhases,
    arc_plan,
    goal_plan,
    sole_rectangles,
    support_phases,
    transition_sizing,
)
from bipedlab.lipm.kinematics import LEFT, RIGHT, pelvis_position, walk_ik
from bipedlab.lipm.pendulum import GRAVITY, sample_phases, solve_chain, time_constant
from bipedlab.lipm.robots import GaitDefaults, Robot, get_robot
from bipedlab.spatial import wrap

DEFAULT_DISTANCE = 2.8
"""Path length of :func:`plan_walk` when neither ``distance`` nor ``goal`` is given, m (paper's demo)."""

MAX_SAMPLES = 5_000_000
"""Largest pattern :func:`plan_walk` samples."""

_CSV_MAGIC = "# bipedlab WalkPattern v1"
_BASE_COLUMNS = (
    "time",
    "com_x",
    "com_y",
    "com_z",
    "com_vx",
    "com_vy",
    "com_vz",
    "zmp_x",
    "zmp_y",
    "left_x",
    "left_y",
    "left_z",
    "left_yaw",
    "right_x",
    "right_y",
    "right_z",
    "right_yaw",
    "support",
    "step",
    "pelvis_yaw",
)


ZMP_REST_TOLERANCE = 1e-3
"""Distance from its final point within which the planned ZMP counts as at rest, m (the preview
servo's ZMP approaches it asymptotically; the LIPM generator's reaches it exactly)."""


@dataclass(frozen=True, eq=False)
class WalkPattern:
    """A sampled walk (immutable arrays, n samples). World frame: x forward, y left, z up; SI units.

    Attributes
    ----------
    time : numpy.ndarray
        (n,) sample times, s, uniformly spaced from 0.
    com, com_velocity : numpy.ndarray
        (n, 3) CoM position (m) and velocity (m/s); z is the constant z_c.
    zmp : numpy.ndarray
        (n, 2) ZMP on the ground, m: the support ankle in single support.
    left_foot, right_foot : numpy.ndarray
        (n, 4) sole poses (x, y, z, yaw): the ankle's projection on the sole, m, and heading, rad.
    support : numpy.ndarray
        (n,) +1 left single support, -1 right single support, 0 double support.
    step : numpy.ndarray
        (n,) swing being executed (0: start shift, k: single support on footprint k and the double
        support after it, n_steps + 1: stop and settling).
    pelvis_yaw : numpy.ndarray
        (n,) heading of the level pelvis, rad; the pelvis origin is ``pelvis_position(robot)``.
    joint_angles : numpy.ndarray
        (n, 12) leg joint angles, rad, in ``joint_names`` order and in the robot's own joint
        convention (:attr:`bipedlab.lipm.robots.Robot.joint_axes`: for ``op3`` the MJCF's).
    joint_names : tuple[str, ...]
        The 12 joint names.
    robot : str
        Name of the robot the pattern was planned for (``get_robot(robot)``).
    com_height : float
        z_c, m.
    """

    time: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    support: np.ndarray
    step: np.ndarray
    pelvis_yaw: np.ndarray
    joint_angles: np.ndarray
    joint_names: tuple[str, ...]
    robot: str
    com_height: float

    def landings(self) -> list[tuple[int, float, float, float]]:
        """Each swing's landing in order: (side, x, y, yaw) of the swing foot at the end of its
        single support (+1 left, -1 right; m, rad), the closing step included."""
        sup = np.asarray(self.support)
        ends = np.flatnonzero((sup != 0) & np.append(sup[1:] != sup[:-1], True))
        out = []
        for k in ends:
            side = -int(sup[k])
            foot = self.left_foot[k] if side > 0 else self.right_foot[k]
            out.append((side, float(foot[0]), float(foot[1]), float(foot[3])))
        return out

    def __post_init__(self):
        n = len(self.time)
        shapes = {
            "com": (n, 3),
            "com_velocity": (n, 3),
            "zmp": (n, 2),
            "left_foot": (n, 4),
            "right_foot": (n, 4),
            "support": (n,),
            "step": (n,),
            "pelvis_yaw": (n,),
            "joint_angles": (n, len(self.joint_names)),
        }
        for name, shape in shapes.items():
            arr = np.array(
                getattr(self, name), dtype=np.int64 if name in ("support", "step") else float
            )
            if arr.shape != shape:
                raise ParameterError(name, arr.shape, f"an array of shape {shape}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        t = np.array(self.time, dtype=float)
        t.setflags(write=False)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    # -- derived quantities ---------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return len(self.time)

    @property
    def duration(self) -> float:
        """Time of the last sample, s."""
        return float(self.time[-1])

    @property
    def walk_duration(self) -> float:
        """When the ZMP comes to rest between the final feet (the robot then just stands), s.

        Average walking speeds are path length over this (the settling time after it is standing).
        """
        moving = np.linalg.norm(self.zmp - self.zmp[-1], axis=1) > ZMP_REST_TOLERANCE
        return float(self.time[np.flatnonzero(moving)[-1] + 1]) if moving.any() else 0.0

    @property
    def rate(self) -> float:
        """Sampling rate, Hz."""
        return float((len(self.time) - 1) / self.time[-1]) if len(self.time) > 1 else 0.0

    @property
    def n_steps(self) -> int:
        """Number of swings."""
        return int(self.step.max()) - 1

    @property
    def com_acceleration(self) -> np.ndarray:
        """(n, 3) CoM acceleration, m/s^2: (g / z_c)(x - p) horizontally (eq. 10), 0 vertically."""
        acc = np.zeros_like(self.com)
        acc[:, :2] = GRAVITY / self.com_height * (self.com[:, :2] - self.zmp)
        return acc

    @property
    def final_com_velocity(self) -> np.ndarray:
        """(2,) horizontal CoM velocity at the last sample, m/s."""
        return self.com_velocity[-1, :2].copy()

    def footprints(self) -> FootstepPlan:
        """The footstep plan walked, recovered from the samples (stance feet in touch-down order).

        Returns
        -------
        FootstepPlan
            The standing feet at the start (the first swing foot first), each single-support stance
            foot, and the final feet, as they appear in ``left_foot`` and ``right_foot`` (m, rad).
        """
        feet = {LEFT: self.left_foot, RIGHT: self.right_foot}
        single = self.support != DOUBLE
        pos, yaw, side = [], [], []
        first = int(np.flatnonzero(single)[0])
        stance = int(self.support[first])
        for s in (-stance, stance):  # the standing feet, the first swing foot first
            pos.append(feet[s][0, :2])
            yaw.append(feet[s][0, 3])
            side.append(s)
        for k in range(2, self.n_steps + 1):
            idx = np.flatnonzero(single & (self.step == k))
            if len(idx) == 0:
                continue
            s = int(self.support[idx[0]])
            pos.append(feet[s][idx[0], :2])
            yaw.append(feet[s][idx[0], 3])
            side.append(s)
        s = -side[-1]
        pos.append(feet[s][-1, :2])
        yaw.append(feet[s][-1, 3])
        side.append(s)
        return FootstepPlan(np.array(pos), np.array(yaw), np.array(side))

    @property
    def distance(self) -> float:
        """Path length walked (through the points between consecutive footprints), m."""
        return self.footprints().path_length

    @property
    def max_joint_speed(self) -> float:
        """Largest finite-difference joint speed over the pattern, rad/s."""
        if len(self.time) < 2:
            return 0.0
        return float(
            np.max(np.abs(np.diff(self.joint_angles, axis=0)) / np.diff(self.time)[:, None])
        )

    def summary(self) -> dict:
        """What a walk plan amounts to, as plain numbers (``lipm plan --json`` prints it).

        Returns
        -------
        dict
            ``steps``; ``distance`` (path length, m); ``duration`` (s, standing to standing);
            ``average_speed`` (path length over the walking time, m/s); ``final_com_velocity``
            (m/s); ``final_pose`` (x m, y m, yaw deg of the last footstep pair's mid-point);
            ``max_joint_speed`` (rad/s); ``first_step_length``, ``steady_step_length`` (median of
            the steps between the two first and two last), ``last_step_length`` (m);
            ``com_height`` (m); ``rate`` (Hz); ``samples``.
        """
        plan = self.footprints()
        lengths = plan.step_geometry()[:, 0]
        inner = lengths[2:-2] if len(lengths) > 4 else lengths[:-1]
        final = plan.final_pose
        return {
            "steps": plan.n_steps,
            "distance": plan.path_length,
            "duration": self.duration,
            "average_speed": plan.path_length / self.walk_duration,
            "final_com_velocity": self.final_com_velocity.tolist(),
            "final_pose": [float(final[0]), float(final[1]), math.degrees(final[2])],
            "max_joint_speed": self.max_joint_speed,
            "first_step_length": round(float(lengths[0]), 12),
            "steady_step_length": float(np.median(inner)) if len(inner) else 0.0,
            "last_step_length": round(float(lengths[-2]), 12) if len(lengths) > 1 else 0.0,
            "com_height": self.com_height,
            "rate": self.rate,
            "samples": self.n_samples,
        }

    def pelvis_position(self, robot: Robot | str | None = None) -> np.ndarray:
        """Pelvis origin at every sample, for a level pelvis carrying the CoM.

        Parameters
        ----------
        robot : Robot or str, optional
            The robot whose CoM offset applies (default: the pattern's own, by name).

        Returns
        -------
        numpy.ndarray
            (n, 3) pelvis origin, world frame, m.
        """
        return pelvis_position(get_robot(robot or self.robot), self.com, self.pelvis_yaw)

    # -- files ----------------------------------------------------------------------------------
    @property
    def columns(self) -> tuple[str, ...]:
        """CSV column names."""
        return _BASE_COLUMNS + self.joint_names

    def to_csv(self, path: str | Path) -> Path:
        """Write every array as one CSV row per sample.

        A header line (``# bipedlab`` with the robot and CoM height) and the column names
        (:attr:`columns`) come first; values carry 17 significant digits, so :meth:`from_csv` reads the
        pattern back exactly.

        Parameters
        ----------
        path : str or Path
            The file to write, atomically; an existing one is replaced only if it is a pattern CSV
            (see :meth:`check_csv_target`).

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        ParameterError
            Naming ``path``, when it exists and is not a pattern CSV.
        """
        path = self.check_csv_target(path)
        table = np.column_stack(
            [
                self.time,
                self.com,
                self.com_velocity,
                self.zmp,
                self.left_foot,
                self.right_foot,
                self.support,
                self.step,
                self.pelvis_yaw,
                self.joint_angles,
            ]
        )
        header = f"{_CSV_MAGIC} robot={self.robot} com_height={self.com_height!r}\n" + ",".join(
            self.columns
        )
        with atomic_path(path) as tmp:
            np.savetxt(tmp, table, delimiter=",", fmt="%.17g", header=header, comments="")
        return path

    @staticmethod
    def check_csv_target(path: str | Path, name: str = "path") -> Path:
        """Check, before any work, that :meth:`to_csv` may write ``path``: it is new, or a pattern
        CSV (its first line the marker ``# bipedlab WalkPattern``), never a file bipedlab did not
        write.

        Parameters
        ----------
        path : str or Path
            The CSV file to write.
        name : str
            The keyword (or option) named in the error.

        Returns
        -------
        Path
            ``path`` as a :class:`~pathlib.Path`.

        Raises
        ------
        ParameterError
            Naming ``name``, when ``path`` exists and is not a pattern CSV.
        """
        return check_owned(name, path, first_line_is(_CSV_MAGIC))

    @classmethod
    def from_csv(cls, path: str | Path) -> WalkPattern:
        """Read a pattern written by :meth:`to_csv`.

        Parameters
        ----------
        path : str or Path
            The CSV file.

        Returns
        -------
        WalkPattern

        Raises
        ------
        ParameterError
            When the file does not exist, is not a pattern CSV, or is truncated.
        """
        path = Path(path)
        if not path.is_file():
            raise ParameterError("path", str(path), "an existing walk CSV file")
        try:
            with path.open(encoding="utf-8") as fh:
                magic = fh.readline().strip()
                names = fh.readline().strip().split(",")
        except UnicodeDecodeError:
            magic, names = "", []  # a binary file: not a pattern CSV
        if not magic.startswith(_CSV_MAGIC) or tuple(names[: len(_BASE_COLUMNS)]) != _BASE_COLUMNS:
            raise ParameterError(
                "path",
                str(path),
                f"a CSV written by WalkPattern.to_csv (first line {_CSV_MAGIC!r})",
            )
        meta = dict(item.split("=", 1) for item in magic[len(_CSV_MAGIC) :].split() if "=" in item)
        try:
            data = np.loadtxt(path, delimiter=",", skiprows=2, ndmin=2)
        except ValueError as exc:
            raise ParameterError("path", str(path), f"numeric CSV rows ({exc})") from None
        if data.shape[1] != len(names):
            raise ParameterError("path", str(path), f"{len(names)} columns per row")
        col = {n: i for i, n in enumerate(names)}
        if not np.all(np.isfinite(data)):
            raise ParameterError("path", str(path), "finite numbers in every row")
        if data.shape[0] < 2 or not np.any(data[:, col["support"]] != DOUBLE):
            raise ParameterError(
                "path",
                str(path),
                "a whole walk: at least two samples and one in "
                "single support (is the file truncated?)",
            )

        def cols(*keys):
            return data[:, [col[k] for k in keys]]

        return cls(
            time=data[:, 0],
            com=cols("com_x", "com_y", "com_z"),
            com_velocity=cols("com_vx", "com_vy", "com_vz"),
            zmp=cols("zmp_x", "zmp_y"),
            left_foot=cols("left_x", "left_y", "left_z", "left_yaw"),
            right_foot=cols("right_x", "right_y", "right_z", "right_yaw"),
            support=data[:, col["support"]].astype(np.int64),
            step=data[:, col["step"]].astype(np.int64),
            pelvis_yaw=data[:, col["pelvis_yaw"]],
            joint_angles=data[:, len(_BASE_COLUMNS) :],
            joint_names=tuple(names[len(_BASE_COLUMNS) :]),
            robot=meta.get("robot", ""),
            com_height=float(meta.get("com_height", "nan")),
        )


# ---------------------------------------------------------------------------------------------------
# Swing foot
# ---------------------------------------------------------------------------------------------------


def minimum_jerk(s) -> np.ndarray:
    """The minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5.

    Parameters
    ----------
    s : float or array_like
        Normalized time in [0, 1].

    Returns
    -------
    numpy.ndarray
        The blend, 0 -> 1 with zero velocity and acceleration at both ends.
    """
    s = np.asarray(s, dtype=float)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def swing_lift(s, height: float) -> np.ndarray:
    """Swing-foot lift 64 h s^3 (1 - s)^3.

    Parameters
    ----------
    s : float or array_like
        Normalized time of the single support, in [0, 1].
    height : float
        Peak lift h, m, reached at s = 1/2.

    Returns
    -------
    numpy.ndarray
        Sole height above the ground, m; 0 at both ends with zero velocity and acceleration.
    """
    s = np.asarray(s, dtype=float)
    return 64.0 * height * (s * (1.0 - s)) ** 3


def feet_trajectories(
    plan: FootstepPlan, ph: SupportPhases, phase: np.ndarray, tau: np.ndarray, step_height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sole poses of both feet and the pelvis yaw at the samples.

    In single support the swing foot moves from footprint k - 1 to k + 1 with a minimum-jerk blend
    in x, y and yaw and :func:`swing_lift` in z; in double support both feet stand. The pelvis yaw
    is midway between the two feet's yaws.

    Parameters
    ----------
    plan : FootstepPlan
        The footprints.
    ph : SupportPhases
        The phases of the walk.
    phase : numpy.ndarray
        (n,) index of the phase each sample lies in.
    tau : numpy.ndarray
        (n,) time since the start of that phase, s.
    step_height : float
        Peak swing lift, m.

    Returns
    -------
    left, right : numpy.ndarray
        (n, 4) sole poses (x, y, z, yaw), world frame, m and rad.
    pelvis_yaw : numpy.ndarray
        (n,) pelvis yaw, rad.
    """
    n_steps = plan.n_steps
    k = ph.step[phase]
    single = ph.support[phase] != DOUBLE
    # The foot that stays: the stance foot in single support; in double support the earlier of the
    # two footprints on the ground (the other one "moves" from and to the same footprint).
    fixed = np.where(k == 0, 1, np.where(k > n_steps, n_steps, k))
    to = np.where(k == 0, 0, np.where(k > n_steps, n_steps + 1, k + 1))
    frm = np.where(single, k - 1, to)
    s = np.where(single, np.clip(tau / ph.duration[phase], 0.0, 1.0), 0.0)
    blend = minimum_jerk(s)
    pos, yaw = plan.position, plan.yaw
    moving_xy = pos[frm] + (pos[to] - pos[frm]) * blend[:, None]
    moving_yaw = yaw[frm] + wrap(yaw[to] - yaw[frm]) * blend
    moving = np.column_stack(
        [moving_xy, np.where(single, swing_lift(s, step_height), 0.0), moving_yaw]
    )
    staying = np.column_stack([pos[fixed], np.zeros(len(k)), yaw[fixed]])
    fixed_is_left = (plan.side[fixed] == LEFT)[:, None]
    left = np.where(fixed_is_left, staying, moving)
    right = np.where(fixed_is_left, moving, staying)
    pelvis_yaw = staying[:, 3] + 0.5 * wrap(moving[:, 3] - staying[:, 3])
    return left, right, pelvis_yaw


# ---------------------------------------------------------------------------------------------------
# The generator
# ---------------------------------------------------------------------------------------------------


def _inside_convex_hull(point: np.ndarray, pts: np.ndarray) -> bool:
    """Whether ``point`` lies in the convex hull of ``pts`` (m, 2) (monotone chain, tolerance 1 mm)."""
    p = sorted(map(tuple, pts))

    def half(seq):
        out = []
        for q in seq:
            while (
                len(out) >= 2
                and (
                    (out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                    - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])
                )
                <= 0
            ):
                out.pop()
            out.append(q)
        return out[:-1]

    hull = np.array(half(p) + half(p[::-1]))
    edges = np.roll(hull, -1, axis=0) - hull
    rel = point - hull
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    return bool(np.all(cross / np.linalg.norm(edges, axis=1) >= -1e-3))


def generate_pattern(robot: Robot, gait: GaitDefaults, plan: FootstepPlan) -> WalkPattern:
    """Sample the walk of ``plan`` with ``gait`` on ``robot`` (see the module docstring).

    Feasibility is checked at the phase boundaries before sampling: the solved start ZMP must lie
    under the standing feet and both legs must reach their feet (IK at every boundary).

    Parameters
    ----------
    robot : Robot
        Leg geometry and joint limits for the IK.
    gait : GaitDefaults
        CoM height (m), timing (s), step height (m) and sampling rate (Hz).
    plan : FootstepPlan
        The footprints to walk.

    Returns
    -------
    WalkPattern
        CoM, ZMP, feet, pelvis yaw and joint angles sampled at ``gait.rate``.

    Raises
    ------
    PlanError
        The start needs a ZMP outside the feet, or the plan has no step.
    ParameterError
        The walk would need more than ``MAX_SAMPLES`` samples at this rate.
    UnreachableError
        A foot is out of reach or a joint beyond its limits (naming the step and time).
    """
    tc = time_constant(gait.com_height)
    ph = support_phases(plan, gait)
    sol = solve_chain(ph.duration, ph.zmp_start, ph.zmp_end, ph.com_start, tc)
    _, corners = sole_rectangles(robot, plan.position[:2], plan.yaw[:2], plan.side[:2])
    if not _inside_convex_hull(sol.zmp_start[0], corners.reshape(-1, 2)):
        raise PlanError(
            f"the start shift needs the ZMP at {sol.zmp_start[0].round(4).tolist()} m, "
            f"outside the standing feet: lengthen start_shift ({gait.start_shift} s) "
            f"or start with smaller steps"
        )
    n = int(math.floor(ph.end_time * gait.rate + 1e-9)) + 1
    if n > MAX_SAMPLES:
        raise ParameterError(
            "rate",
            gait.rate,
            f"at most {MAX_SAMPLES} samples "
            f"(<= {MAX_SAMPLES / ph.end_time:.0f} Hz for this {ph.end_time:.1f} s walk)",
        )
    boundary_t = np.concatenate([ph.start, [ph.end_time]])
    _sample(
        robot, gait, plan, ph, sol, tc, boundary_t
    )  # IK at the boundaries: fail before sampling
    return _sample(robot, gait, plan, ph, sol, tc, np.arange(n) / gait.rate)


def _sample(robot, gait, plan, ph, sol, tc, t) -> WalkPattern:
    com_xy, vel_xy, _, zmp, phase = sample_phases(
        t, ph.start, ph.duration, sol.zmp_start, sol.zmp_end, sol.com, sol.com_velocity, tc
    )
    return assemble_pattern(
        robot, gait, plan, ph, phase, t, t - ph.start[phase], com_xy, vel_xy, zmp
    )


def assemble_pattern(
    robot: Robot,
    gait: GaitDefaults,
    plan: FootstepPlan,
    phases: SupportPhases,
    phase: np.ndarray,
    t: np.ndarray,
    tau: np.ndarray,
    com_xy: np.ndarray,
    com_velocity_xy: np.ndarray,
    zmp: np.ndarray,
) -> WalkPattern:
    """A :class:`WalkPattern` from a generator's CoM and ZMP: swing feet, pelvis yaw and leg IK.

    Every pattern generator (the closed-form LIPM here, ZMP preview control in
    :mod:`bipedlab.lipm.preview`) ends the same way once it has its CoM; this is that end.

    Parameters
    ----------
    robot, gait, plan, phases
        The robot, its gait, the footstep plan and its support phases.
    phase : ndarray (n,) of int
        Support phase of each sample.
    t : ndarray (n,)
        Sample times, s.
    tau : ndarray (n,)
        Time since the start of each sample's phase, s.
    com_xy, com_velocity_xy : ndarray (n, 2)
        Horizontal CoM position (m) and velocity (m/s), world frame; the CoM height is
        ``gait.com_height``.
    zmp : ndarray (n, 2)
        ZMP, m.

    Returns
    -------
    WalkPattern

    Raises
    ------
    UnreachableError
        When a foot target is outside a leg's workspace.
    """
    left, right, pelvis_yaw = feet_trajectories(plan, phases, phase, tau, gait.step_height)
    n = len(t)
    com = np.column_stack([com_xy, np.full(n, gait.com_height)])
    steps = phases.step[phase]
    joints = walk_ik(
        robot,
        pelvis_position(robot, com, pelvis_yaw),
        pelvis_yaw,
        left,
        right,
        steps=steps,
        times=t,
    )
    return WalkPattern(
        time=t,
        com=com,
        com_velocity=np.column_stack([com_velocity_xy, np.zeros(n)]),
        zmp=zmp,
        left_foot=left,
        right_foot=right,
        support=phases.support[phase],
        step=steps,
        pelvis_yaw=pelvis_yaw,
        joint_angles=joints,
        joint_names=robot.joint_names,
        robot=robot.name,
        com_height=gait.com_height,
    )


def _step_ratio(gait: GaitDefaults) -> float:
    """Longest planned step per unit steady step (the capture step, or the second step)."""
    sz = transition_sizing(gait)
    return max(1.0, sz.last_step, sz.second_step_per_length + 0.25 * sz.second_step_per_first)


def plan_walk(
    robot: Robot | str,
    *,
    step_length: float | None = None,
    step_width: float | None = None,
    single_support: float | None = None,
    com_height: float | None = None,
    distance: float | None = None,
    turn: float = 0.0,
    rate: float | None = None,
    goal=None,
    double_support: float | None = None,
    step_height: float | None = None,
) -> WalkPattern:
    """Plan a walk from standing to standing: footsteps, CoM, ZMP, feet and joint angles.

    Every argument left ``None`` takes the robot's default (:attr:`Robot.gait`).

    Parameters
    ----------
    robot : Robot or str
        The robot or a built-in name (``af10``, ``op3``).
    step_length : float
        Steady step length 2y, m.
    step_width : float
        Step width 2x (distance between the ankles), m.
    single_support : float
        T_s, s.
    com_height : float
        z_c, m.
    distance : float
        Path length to walk, m (default :data:`DEFAULT_DISTANCE`); ignored with ``goal``.
    turn : float
        Total heading change over the walk, rad (positive left), spread over the steps within the
        robot's per-step turn limit; with ``distance = 0`` the robot turns in place.
    rate : float
        Sampling rate, Hz.
    goal : array_like, optional
        (x, y, yaw) to walk to (m, m, rad) from standing at the origin facing +x.
    double_support : float
        T_d between steps, s (0: the paper's instantaneous support exchange).
    step_height : float
        Swing-foot lift, m.

    Returns
    -------
    WalkPattern

    Raises
    ------
    ParameterError
        A parameter outside its valid range (named, with the range), before anything is computed.
    PlanError, UnreachableError
        The walk cannot be planned within the robot's limits.
    """
    robot = get_robot(robot)
    gait = robot.check_gait(
        robot.gait.with_(
            step_length=step_length,
            step_width=step_width,
            single_support=single_support,
            com_height=com_height,
            rate=rate,
            double_support=double_support,
            step_height=step_height,
        )
    )
    turn = check_range("turn", turn, -4 * math.pi, 4 * math.pi, unit="rad")
    longest = robot.limits.max_length / _step_ratio(gait)
    check_range(
        "step_length",
        gait.step_length,
        0.0,
        round(longest, 4),
        unit=f"m ({robot.name}: the longest planned step, {_step_ratio(gait):.3f} x the "
        f"steady one, must stay <= {robot.limits.max_length} m)",
    )
    if goal is not None:
        goal = np.asarray(goal, dtype=float).reshape(-1)
        if goal.size != 3 or not np.all(np.isfinite(goal)):
            raise ParameterError("goal", goal.tolist(), "3 finite numbers: x m, y m, yaw rad")
        if np.hypot(goal[0], goal[1]) > 1000.0:
            raise ParameterError("goal", goal.tolist(), "a goal within 1000 m")
        make_plan = lambda g: goal_plan(robot, g, goal)  # noqa: E731
    else:
        distance = check_range(
            "distance", DEFAULT_DISTANCE if distance is None else distance, 0.0, 1000.0, unit="m"
        )
        if distance == 0.0 and turn == 0.0:
            raise ParameterError("distance", distance, "distance > 0 m, or a non-zero turn")
        if distance > 0 and gait.step_length == 0.0:
            raise ParameterError("step_length", 0.0, "step_length > 0 m to walk a distance")
        make_plan = lambda g: arc_plan(robot, g, distance, turn)  # noqa: E731
    plan = make_plan(gait)
    try:
        return generate_pattern(robot, gait, plan)
    except UnreachableError as exc:
        best = _longest_reachable_step(robot, gait, make_plan)
        if best is not None and best < gait.step_length:
            raise ParameterError(
                "step_length",
                gait.step_length,
                f"<= {best:.3f} m, the longest step {robot.name}'s legs reach at "
                f"com_height = {gait.com_height} m",
                hint=str(exc),
            ) from None
        raise


def _longest_reachable_step(robot: Robot, gait: GaitDefaults, make_plan) -> float | None:
    """Largest steady step length (m) whose walk the legs reach, by bisection; None if none does."""

    def reachable(step: float) -> bool:
        g = gait.with_(step_length=step)
        try:
            generate_pattern(robot, g, make_plan(g))
        except (UnreachableError, PlanError, ParameterError):
            return False
        return True

    lo, hi = 0.0, gait.step_length
    if not reachable(0.1 * hi):
        return None
    lo = 0.1 * hi
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reachable(mid) else (lo, mid)
    return lo
