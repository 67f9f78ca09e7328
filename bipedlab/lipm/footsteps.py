"""Footstep plans: where each foot lands, and the support phases they define.

A :class:`FootstepPlan` lists footprints in the order the feet touch the ground: footprints 0 and 1 are
the standing feet at the start, footprint k + 1 is where swing k lands while footprint k supports the
body, and the last two are the standing feet at the end. Positions are the ankles' ground points in the
world frame (x forward, y left), yaw positive to the left.

Placement (paper eq. 14). A step's walking primitive ends with the CoM at (y, -/+x) from the support
ankle (half step length y, half width x), rotated by the support foot's heading; the next ankle is that
point plus the next primitive's start offset, rotated by the *next* heading:

    P[k+1] = P[k] + R(psi[k]) h[k] + R(psi[k+1]) h[k],    h[k] = (l[k] / 2, -side[k] w / 2).

Straight walking chains equal steps; turning spreads the heading change over the steps; turning in
place (l = 0) rotates the feet about the point between them.

Start and stop (paper section 3.2: "a nearer footstep speeds the CoM up, a farther one slows it down").
A walk starts from standing with a small first step and stops with one larger step, sized with the LIPM
so that the CoM enters the steady primitive exactly and comes to rest (see :class:`TransitionSizing`):

* the first step is short (about half a step) and the second one slightly longer than steady, so that
  after the start shift the CoM is exactly on the paper's periodic primitive from the third step on;
* the last step lands at the capture point of the steady primitive, y (1 + coth(T_s / 2 T_c)) ahead
  (eq. 13 with xi = x + T_c v), then the trailing foot closes beside it: "one larger step".
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bipedlab._io import first_line_is, write_owned
from bipedlab.errors import ParameterError, PlanError, check_range
from bipedlab.lipm.kinematics import LEFT, RIGHT
from bipedlab.lipm.pendulum import (
    lipm_state,
    periodic_state,
    solve_chain,
    time_constant,
)
from bipedlab.lipm.robots import GaitDefaults, Robot
from bipedlab.spatial import rot2, wrap

_CSV_MAGIC = "# bipedlab FootstepPlan v1"


def _is_plan_npz(path: Path) -> bool:
    """Whether ``path`` is an ``.npz`` a :class:`FootstepPlan` wrote (its ``format`` entry)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return "format" in data.files and str(data["format"]) == _CSV_MAGIC.lstrip("# ")
    except (OSError, ValueError, EOFError):
        return False


@dataclass(frozen=True, eq=False)
class FootstepPlan:
    """Footprints in touch-down order (immutable arrays).

    Attributes
    ----------
    position : numpy.ndarray
        (m, 2) ankle ground point of each footprint, world frame, m.
    yaw : numpy.ndarray
        (m,) heading of each footprint, rad.
    side : numpy.ndarray
        (m,) +1 left foot, -1 right foot; alternating.
    """

    position: np.ndarray
    yaw: np.ndarray
    side: np.ndarray

    def __post_init__(self):
        pos = np.array(self.position, dtype=float).reshape(-1, 2)
        yaw = np.array(self.yaw, dtype=float).reshape(-1)
        side = np.array(self.side, dtype=np.int64).reshape(-1)
        if len(pos) < 2 or len(yaw) != len(pos) or len(side) != len(pos):
            raise PlanError(
                f"a footstep plan needs >= 2 footprints with one yaw and side each "
                f"(got {len(pos)}, {len(yaw)}, {len(side)})"
            )
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(yaw))):
            raise PlanError("footprint positions and yaws must be finite")
        if np.any(np.abs(side) != 1) or np.any(side[1:] != -side[:-1]):
            raise PlanError("footprint sides must alternate between +1 (left) and -1 (right)")
        for name, arr in (("position", pos), ("yaw", yaw), ("side", side)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    # -- what the plan says ---------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of swings (footprints after the first two)."""
        return len(self.position) - 2

    def stance_pose(self, k: int) -> np.ndarray:
        """Pose of the point between footprints ``k`` and ``k + 1``.

        Parameters
        ----------
        k : int
            Index of the first footprint, 0 .. m - 2.

        Returns
        -------
        numpy.ndarray
            ``(x, y, yaw)``: the midpoint of the two ankles (world frame, m) and their mean heading
            (rad, in (-pi, pi]).
        """
        mid = 0.5 * (self.position[k] + self.position[k + 1])
        yaw = wrap(self.yaw[k] + 0.5 * wrap(self.yaw[k + 1] - self.yaw[k]))
        return np.array([mid[0], mid[1], float(yaw)])

    @property
    def start_pose(self) -> np.ndarray:
        """Pose between the standing feet at the start, (x, y, yaw)."""
        return self.stance_pose(0)

    @property
    def final_pose(self) -> np.ndarray:
        """Pose between the standing feet at the end, (x, y, yaw)."""
        return self.stance_pose(len(self.position) - 2)

    @property
    def path_length(self) -> float:
        """Distance walked along the path, m: the sum of the step lengths.

        With eq. 14's placement a step of length l turning by d psi advances l cos(d psi / 2) in the
        mean heading, so each forward advance is divided by that cosine.
        """
        geom = self.step_geometry()
        return float(np.sum(geom[:, 0] / np.cos(geom[:, 2] / 2)))

    @property
    def total_turn(self) -> float:
        """Heading change from the start to the end, rad (unwrapped along the plan)."""
        return float(np.sum(wrap(np.diff(self.yaw))))

    def step_geometry(self) -> np.ndarray:
        """Forward length, width and turn of each swing.

        Measured from the stance footprint k to the landing k + 1 in their mean heading, the width
        positive when the feet are on their own sides (left foot to the left).

        Returns
        -------
        numpy.ndarray
            (n_steps, 3): forward length (m), width (m) and turn (rad, positive to the left).
        """
        k = np.arange(1, len(self.position) - 1)
        d = self.position[k + 1] - self.position[k]
        turn = wrap(self.yaw[k + 1] - self.yaw[k])
        mean = self.yaw[k] + 0.5 * turn
        c, s = np.cos(mean), np.sin(mean)
        forward = c * d[:, 0] + s * d[:, 1]
        lateral = -s * d[:, 0] + c * d[:, 1]
        return np.stack([forward, -self.side[k] * lateral, turn], axis=1)

    # -- limits ---------------------------------------------------------------------------------
    def check(self, robot: Robot) -> FootstepPlan:
        """Check every swing against ``robot``'s limits.

        Checked per swing: forward length, width, turn, and that the soles of the stance and the
        landing foot do not overlap.

        Parameters
        ----------
        robot : Robot
            The robot whose :attr:`Robot.limits` and sole size apply.

        Returns
        -------
        FootstepPlan
            The plan itself, so that calls chain.

        Raises
        ------
        PlanError
            For the first swing beyond a limit, naming the step, the value and the limit.
        """
        lim = robot.limits
        geom = self.step_geometry()
        tol = 1e-9
        for i, (length, width, turn) in enumerate(geom, start=1):
            if not -lim.max_backward - tol <= length <= lim.max_length + tol:
                raise PlanError(
                    f"step {i}: length {length:.4f} m is outside {robot.name}'s limit "
                    f"-{lim.max_backward} <= length <= {lim.max_length} m"
                )
            if not lim.min_width - tol <= width <= lim.max_width + tol:
                raise PlanError(
                    f"step {i}: width {width:.4f} m is outside {robot.name}'s limit "
                    f"{lim.min_width} <= width <= {lim.max_width} m"
                )
            if abs(turn) > lim.max_turn + tol:
                raise PlanError(
                    f"step {i}: turn {math.degrees(turn):.2f} deg is outside "
                    f"{robot.name}'s limit |turn| <= {math.degrees(lim.max_turn):.2f} deg"
                )
        k = np.arange(1, len(self.position) - 1)
        overlap = soles_overlap(
            robot,
            self.position[k],
            self.yaw[k],
            self.side[k],
            self.position[k + 1],
            self.yaw[k + 1],
            self.side[k + 1],
        )
        if np.any(overlap):
            i = int(np.flatnonzero(overlap)[0]) + 1
            raise PlanError(
                f"step {i}: the soles overlap (step_width {geom[i - 1, 1]:.4f} m, turn "
                f"{math.degrees(geom[i - 1, 2]):.2f} deg): widen the step or turn less "
                f"per step"
            )
        return self

    # -- files ----------------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> Path:
        """Write the plan as CSV rows ``index, side, x, y, yaw`` (m, rad) after a ``# bipedlab`` header.

        Values carry 17 significant digits, so :meth:`from_csv` reads the plan back exactly.

        Parameters
        ----------
        path : str or Path
            The file to write, atomically; an existing one only if it is a footstep CSV.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        ParameterError
            ``path`` exists and bipedlab did not write it.
        """

        def write(tmp: Path) -> None:
            with tmp.open("w", newline="") as fh:
                fh.write(_CSV_MAGIC + "\n")
                w = csv.writer(fh)
                w.writerow(["index", "side", "x", "y", "yaw"])
                for i, ((x, y), yaw, side) in enumerate(zip(self.position, self.yaw, self.side)):
                    w.writerow([i, int(side), repr(float(x)), repr(float(y)), repr(float(yaw))])

        return write_owned(path, write, first_line_is(_CSV_MAGIC))

    @classmethod
    def from_csv(cls, path: str | Path) -> FootstepPlan:
        """Read a plan written by :meth:`to_csv`.

        Parameters
        ----------
        path : str or Path
            The CSV file.

        Returns
        -------
        FootstepPlan

        Raises
        ------
        ParameterError
            If the file does not exist or is not a footstep CSV.
        PlanError
            If its footprints do not form a valid plan.
        """
        path = Path(path)
        if not path.is_file():
            raise ParameterError("path", str(path), "an existing footstep CSV file")
        rows = [r for r in csv.reader(line for line in path.open() if not line.startswith("#"))]
        try:
            body = np.array([[float(v) for v in r] for r in rows[1:]])
            return cls(body[:, 2:4], body[:, 4], body[:, 1].astype(int))
        except (ValueError, IndexError):
            raise ParameterError(
                "path", str(path), "a CSV written by FootstepPlan.to_csv"
            ) from None

    def to_npz(self, path: str | Path) -> Path:
        """Write the arrays ``position``, ``yaw`` and ``side`` to a ``.npz`` file.

        Parameters
        ----------
        path : str or Path
            The file to write, atomically; an existing one only if it is a footstep plan's.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        ParameterError
            ``path`` exists and bipedlab did not write it.
        """

        def write(tmp: Path) -> None:
            with tmp.open("wb") as fh:
                np.savez(
                    fh,
                    position=self.position,
                    yaw=self.yaw,
                    side=self.side,
                    format=np.array(_CSV_MAGIC.lstrip("# ")),
                )

        return write_owned(path, write, _is_plan_npz)

    @classmethod
    def from_npz(cls, path: str | Path) -> FootstepPlan:
        """Read a plan written by :meth:`to_npz`.

        Parameters
        ----------
        path : str or Path
            The ``.npz`` file.

        Returns
        -------
        FootstepPlan
        """
        with np.load(path) as data:
            return cls(data["position"], data["yaw"], data["side"])

    def save(self, path: str | Path) -> Path:
        """Write the plan as NPZ if ``path`` ends in ``.npz``, otherwise as CSV.

        Parameters
        ----------
        path : str or Path
            The file to write.

        Returns
        -------
        Path
            ``path``.
        """
        return self.to_npz(path) if str(path).endswith(".npz") else self.to_csv(path)

    @classmethod
    def load(cls, path: str | Path) -> FootstepPlan:
        """Read a plan from NPZ if ``path`` ends in ``.npz``, otherwise from CSV.

        Parameters
        ----------
        path : str or Path
            A file written by :meth:`save`.

        Returns
        -------
        FootstepPlan
        """
        return cls.from_npz(path) if str(path).endswith(".npz") else cls.from_csv(path)


def sole_rectangles(robot: Robot, position, yaw, side) -> tuple[np.ndarray, np.ndarray]:
    """The sole rectangles of footprints.

    Each sole is ``robot.foot_length`` by ``robot.foot_width``, centred at ``robot.sole_center`` from
    the ankle in the foot frame (its lateral offset mirrored by ``side``) and turned by ``yaw``.

    Parameters
    ----------
    robot : Robot
        Sole size and offset.
    position : array_like
        (n, 2) ankle ground points, world frame, m.
    yaw : array_like
        (n,) headings, rad.
    side : array_like
        (n,) +1 left, -1 right.

    Returns
    -------
    center : numpy.ndarray
        (n, 2) sole centres, world frame, m.
    corners : numpy.ndarray
        (n, 4, 2) corners, counter-clockwise from front-left, m.
    """
    position = np.asarray(position, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    side = np.asarray(side).reshape(-1)
    c, s = np.cos(yaw), np.sin(yaw)
    ox, oy = robot.sole_center[0], robot.sole_center[1] * side
    center = position + np.stack([c * ox - s * oy, s * ox + c * oy], -1)
    hx, hy = robot.foot_length / 2, robot.foot_width / 2
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    corners = center[:, None, :] + np.einsum(
        "nij,kj->nki", np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2), local
    )
    return center, corners


def soles_overlap(robot: Robot, pos_a, yaw_a, side_a, pos_b, yaw_b, side_b) -> np.ndarray:
    """Whether the soles of footprint pairs (a[i], b[i]) overlap (separating-axis test).

    Touching edges count as apart.

    Parameters
    ----------
    robot : Robot
        Sole size and offset.
    pos_a, yaw_a, side_a : array_like
        (n, 2) ankle points (m), (n,) headings (rad) and (n,) sides of the first footprints.
    pos_b, yaw_b, side_b : array_like
        The same for the second footprints.

    Returns
    -------
    numpy.ndarray
        (n,) bool, True where the two soles overlap.
    """
    _, ca = sole_rectangles(robot, pos_a, yaw_a, side_a)
    _, cb = sole_rectangles(robot, pos_b, yaw_b, side_b)
    yaw_a = np.asarray(yaw_a, dtype=float).reshape(-1)
    yaw_b = np.asarray(yaw_b, dtype=float).reshape(-1)
    separated = np.zeros(len(ca), dtype=bool)
    for yaw in (yaw_a, yaw_a + np.pi / 2, yaw_b, yaw_b + np.pi / 2):
        axis = np.stack([np.cos(yaw), np.sin(yaw)], -1)
        pa = np.einsum("nkj,nj->nk", ca, axis)
        pb = np.einsum("nkj,nj->nk", cb, axis)
        separated |= (pa.max(1) <= pb.min(1)) | (pb.max(1) <= pa.min(1))
    return ~separated


# ---------------------------------------------------------------------------------------------------
# Support phases: the timing a plan and a gait define
# ---------------------------------------------------------------------------------------------------

DOUBLE = 0
"""Support code of a double-support phase (LEFT = +1 and RIGHT = -1 for single support)."""


@dataclass(frozen=True, eq=False)
class SupportPhases:
    """The phases of a walk: start shift, single supports (with double supports between), stop, settle.

    Attributes
    ----------
    start, duration : numpy.ndarray
        (m,) start time and duration of each phase, s.
    zmp_start, zmp_end : numpy.ndarray
        (m, 2) ZMP at the start and end of each phase, m: the support ankle in single support, a
        linear ramp in double support. ``zmp_start[0]`` is NaN: the pattern solves it.
    support : numpy.ndarray
        (m,) +1 left, -1 right single support, 0 double support.
    step : numpy.ndarray
        (m,) swing being executed: 0 the start shift, k for single support on footprint k and the
        double support after it, n_steps + 1 for the stop shift and settling.
    single_support_phase : numpy.ndarray
        (n_steps,) phase index of the single support on footprint k = 1 .. n_steps.
    com_start : numpy.ndarray
        (2,) CoM at rest at the start: between the standing feet, m.
    """

    start: np.ndarray
    duration: np.ndarray
    zmp_start: np.ndarray
    zmp_end: np.ndarray
    support: np.ndarray
    step: np.ndarray
    single_support_phase: np.ndarray
    com_start: np.ndarray

    @property
    def end_time(self) -> float:
        """Total duration, s."""
        return float(self.start[-1] + self.duration[-1])


def support_phases(plan: FootstepPlan, gait: GaitDefaults) -> SupportPhases:
    """The phases of walking ``plan`` with ``gait``'s timing.

    Start shift (T_start, ZMP from a solved point to the first stance ankle); for each swing k a
    single support on footprint k (T_s, ZMP at the ankle, the paper) and, when T_d > 0, a double
    support ramping the ZMP to the next ankle; the stop shift (T_stop, ZMP from the last stance ankle
    to between the final feet); a settling phase (ZMP held there).

    Parameters
    ----------
    plan : FootstepPlan
        The footprints.
    gait : GaitDefaults
        The phase durations, s.

    Returns
    -------
    SupportPhases

    Raises
    ------
    PlanError
        If the plan has no swing.
    """
    n = plan.n_steps
    if n < 1:
        raise PlanError("a walk needs at least one step")
    pos = plan.position
    rows = [(gait.start_shift, np.full(2, np.nan), pos[1], DOUBLE, 0)]
    ss_index = []
    for k in range(1, n + 1):
        ss_index.append(len(rows))
        rows.append((gait.single_support, pos[k], pos[k], int(plan.side[k]), k))
        if k < n and gait.double_support > 0.0:
            rows.append((gait.double_support, pos[k], pos[k + 1], DOUBLE, k))
    final_mid = 0.5 * (pos[-1] + pos[-2])
    rows.append((gait.stop_shift, pos[n], final_mid, DOUBLE, n + 1))
    if gait.settle > 0.0:
        rows.append((gait.settle, final_mid, final_mid, DOUBLE, n + 1))
    duration = np.array([r[0] for r in rows])
    start = np.concatenate([[0.0], np.cumsum(duration)[:-1]])
    return SupportPhases(
        start,
        duration,
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        np.array([r[3] for r in rows]),
        np.array([r[4] for r in rows]),
        np.array(ss_index),
        0.5 * (pos[0] + pos[1]),
    )


# ---------------------------------------------------------------------------------------------------
# Start and stop sizing
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TransitionSizing:
    """How the first and last steps are sized for a gait's timing (all per unit step or width).

    Attributes
    ----------
    second_step_per_length, second_step_per_first : float
        The second step is ``a * step_length + b * first_step`` (forward), m.
    first_lateral : float
        Outward shift of the first landing, per unit step width.
    last_step : float
        The last (capture) step is ``last_step * step_length`` long.
    last_lateral : float
        Outward shift of the footprint before the capture step, per unit step width.
    """

    second_step_per_length: float
    second_step_per_first: float
    first_lateral: float
    last_step: float
    last_lateral: float


_SIZING_STRIDES = (
    30  # steady strides in the sizing walk: 0.14^30 of the far end's influence remains
)


def transition_sizing(gait: GaitDefaults) -> TransitionSizing:
    """Size the start and stop so the walk is exactly on the steady primitive in between.

    Per axis the LIPM is linear, so each condition is an affine equation in one unknown, solved from
    a few evaluations of a long canonical straight walk (unit step length and width):

    * stop: the DCM, integrated backward from the final rest point, must equal the steady orbit's DCM
      at the end of the last steady single support; unknowns: the capture step's length (forward) and
      an outward shift of the footprint before it (lateral);
    * start: the CoM, integrated forward from rest, must be on the orbit at the start of the third
      single support; unknowns: the second step's length and an outward shift of the first landing.

    Parameters
    ----------
    gait : GaitDefaults
        Only the timing (T_s, T_d, start, stop, settle, s) and the CoM height (m) matter; results are
        cached per timing.

    Returns
    -------
    TransitionSizing
        Coefficients per unit step length and width.
    """
    return _sizing(
        gait.single_support,
        gait.double_support,
        gait.start_shift,
        gait.stop_shift,
        gait.settle,
        gait.com_height,
    )


@functools.lru_cache(maxsize=64)
def _sizing(ts, td, t_start, t_stop, t_settle, z) -> TransitionSizing:
    gait = GaitDefaults(1.0, 1.0, ts, td, z, 0.0, t_start, t_stop, t_settle, 100.0)
    tc = time_constant(z)
    x_orb, v_orb = periodic_state(np.array([1.0, 1.0]), np.array([1.0, -1.0]), ts, td, tc)
    x_end, v_end = lipm_state(ts, x_orb, v_orb, tc)
    dcm_end_orbit = x_end + tc * v_end  # at the end of a steady single support, rel. to its ankle

    def orbit_rel(vec, side):  # orbit coordinates (next foot at +w) -> world, heading 0
        return np.array([vec[0], -side * vec[1]])

    def chain(lengths, offsets):
        plan = place_footprints(lengths, np.zeros(len(lengths) + 2), 1.0, LEFT, offsets)
        ph = support_phases(plan, gait)
        sol = solve_chain(ph.duration, ph.zmp_start, ph.zmp_end, ph.com_start, tc)
        return plan, ph, sol

    steady = [1.0] * _SIZING_STRIDES

    def stop_residual(last, shift):
        lengths = steady + [last, 0.0]
        n = len(lengths)
        plan, ph, sol = chain(lengths, {n - 1: shift})
        k = n - 2  # the last steady support
        got = sol.dcm[ph.single_support_phase[k - 1] + 1]
        want = plan.position[k] + orbit_rel(dcm_end_orbit, plan.side[k])
        return got - want

    r0, r1 = stop_residual(1.0, 0.0), stop_residual(2.0, 1.0)
    last = 1.0 - r0[0] / (r1[0] - r0[0])
    last_lateral = -r0[1] / (r1[1] - r0[1])

    def start_residual(first, second, shift):
        lengths = [first, second] + steady + [last, 0.0]
        n = len(lengths)
        plan, ph, sol = chain(lengths, {2: shift, n - 1: last_lateral})
        got = sol.com[ph.single_support_phase[2]]  # start of the single support on footprint 3
        want = plan.position[3] + orbit_rel(x_orb, plan.side[3])
        return got - want

    base, d_first, d_second = (
        start_residual(0.0, 0.0, 0.0),
        start_residual(1.0, 0.0, 0.0),
        start_residual(0.0, 1.0, 1.0),
    )
    per_second = d_second[0] - base[0]
    return TransitionSizing(
        second_step_per_length=float(-base[0] / per_second),
        second_step_per_first=float(-(d_first[0] - base[0]) / per_second),
        first_lateral=float(-base[1] / (d_second[1] - base[1])),
        last_step=float(last),
        last_lateral=float(last_lateral),
    )


def place_footprints(
    lengths,
    headings,
    width: float,
    first_swing: int,
    lateral_offsets: dict[int, float] | None = None,
    start=(0.0, 0.0),
) -> FootstepPlan:
    """Footprints from per-swing lengths and per-footprint headings (eq. 14).

    Parameters
    ----------
    lengths : array_like
        (n,) forward length of each swing along the path, m.
    headings : array_like
        (n + 2,) yaw of each footprint, rad (the first two: the standing feet).
    width : float
        Lateral distance between the ankles, m.
    first_swing : int
        Side of the foot that swings first (+1 left, -1 right).
    lateral_offsets : dict, optional
        ``{footprint index: outward shift in m}`` applied after placement (start/stop sizing).
    start : tuple
        (x, y) of the point between the standing feet, m.

    Returns
    -------
    FootstepPlan
        n + 2 footprints, not checked against any robot's limits.
    """
    lengths = np.asarray(lengths, dtype=float)
    headings = np.asarray(headings, dtype=float)
    n = len(lengths)
    side = first_swing * (-1) ** np.arange(n + 2)
    pos = np.empty((n + 2, 2))
    left_of = lambda k: rot2(headings[k]) @ np.array([0.0, side[k] * width / 2])  # noqa: E731
    pos[0] = np.asarray(start, dtype=float) + left_of(0)
    pos[1] = np.asarray(start, dtype=float) + left_of(1)
    for k in range(1, n + 1):  # eq. 14: end of primitive k, then start of primitive k + 1
        half = np.array([lengths[k - 1] / 2, -side[k] * width / 2])
        pos[k + 1] = pos[k] + rot2(headings[k]) @ half + rot2(headings[k + 1]) @ half
    for k, shift in (lateral_offsets or {}).items():
        pos[k] += rot2(headings[k]) @ np.array([0.0, side[k] * shift])
    return FootstepPlan(pos, headings, side)


# ---------------------------------------------------------------------------------------------------
# Plans along paths
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PathLeg:
    """A piece of the walking path: ``length`` m of path turning by ``turn`` rad (0 m: in place).

    Attributes
    ----------
    length : float
        Path length, m (>= 0).
    turn : float
        Heading change over the piece, rad, positive to the left.
    """

    length: float
    turn: float = 0.0


def run_lengths(length: float, step_length: float, sizing: TransitionSizing) -> list[float]:
    """Step lengths of a straight walk of ``length`` m from standing to standing.

    ``[first, second, steady..., last]``: the steady step is ``step_length`` when a first step between
    1/4 and 1 step fits the distance, otherwise slightly shorter (with a half first step).

    Parameters
    ----------
    length : float
        Distance to walk, m.
    step_length : float
        The gait's steady step length, m.
    sizing : TransitionSizing
        How the second and last steps follow from the steady and first steps.

    Returns
    -------
    list of float
        Step lengths, m, summing to ``length``.
    """
    a, b, last = sizing.second_step_per_length, sizing.second_step_per_first, sizing.last_step
    s = step_length
    if s > 0:
        n_max = int(math.floor(length / s - a - last)) if length / s > a + last else -1
        for n in range(n_max, -1, -1):
            first = (length - s * (a + n + last)) / (1.0 + b)
            if 0.25 * s - 1e-12 <= first <= s + 1e-12:
                return [first, a * s + b * first] + [s] * n + [last * s]
    fixed = 0.5 * (1.0 + b) + a + last  # first = s / 2
    n = max(0, math.ceil(length / step_length - fixed - 1e-9)) if step_length > 0 else 0
    s = length / (fixed + n)
    return [0.5 * s, (a + 0.5 * b) * s] + [s] * n + [last * s]


@functools.lru_cache(maxsize=64)
def free_turn(robot: Robot, width: float) -> float:
    """Largest in-place turn per step whose soles stay apart at ``width``.

    Found by bisection on the sole-overlap test of an in-place step, either foot first, either way;
    5 % is kept as a margin. Cached per robot and width.

    Parameters
    ----------
    robot : Robot
        Sole size and turn limit.
    width : float
        Lateral distance between the ankles, m.

    Returns
    -------
    float
        Turn per step, rad, at most ``robot.limits.max_turn``.
    """
    lo, hi = 0.0, robot.limits.max_turn

    def clear(theta: float) -> bool:
        ok = True
        for first in (LEFT, RIGHT):
            for sign in (1.0, -1.0):
                plan = place_footprints([0.0], [0.0, 0.0, sign * theta], width, first)
                ok &= not bool(
                    soles_overlap(
                        robot,
                        plan.position[1],
                        plan.yaw[1],
                        plan.side[1],
                        plan.position[2],
                        plan.yaw[2],
                        plan.side[2],
                    )[0]
                )
        return ok

    if clear(hi):
        return hi
    for _ in range(16):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if clear(mid) else (lo, mid)
    return 0.95 * lo


def plan_path(
    robot: Robot, gait: GaitDefaults, legs: list[PathLeg], start=(0.0, 0.0, 0.0)
) -> FootstepPlan:
    """Footsteps along a path made of legs, from standing at ``start`` to standing at its end.

    Each leg of positive length is walked as one run: small first step, steady steps, capture step
    (:func:`run_lengths`), the heading turning in proportion to the path walked; a zero-length leg
    turns in place in equal steps. The plan ends with the trailing foot closing beside the last one.

    Parameters
    ----------
    robot : Robot
        The robot whose limits and sole size apply.
    gait : GaitDefaults
        Step length and width (m) and timing (s); the timing sizes the first and last steps.
    legs : list[PathLeg]
        The path, in order.
    start : array_like
        (x, y, yaw) of the point between the standing feet at the start, world frame, m and rad.

    Returns
    -------
    FootstepPlan
        The plan, checked against the robot's limits.

    Raises
    ------
    PlanError
        When the path is empty or a step would exceed the robot's limits.
    """
    legs = [leg for leg in legs if leg.length > 1e-12 or abs(leg.turn) > 1e-12]
    if not legs:
        raise PlanError("nothing to walk: the path has no length and no turn")
    sizing = transition_sizing(gait)
    lim = robot.limits
    lengths: list[float] = []
    headings = [float(start[2])] * 2
    for leg in legs:
        if leg.length > 1e-12:
            step = gait.step_length
            for _ in range(20):  # shorten the steps until the heading change per step fits
                run = run_lengths(leg.length, step, sizing)
                worst = abs(leg.turn) * max(run) / leg.length
                if worst <= lim.max_turn * (1 - 1e-9) or step < 1e-3:
                    break
                step *= lim.max_turn / worst * 0.999
            u = np.cumsum(run)
            lengths += run
            headings += list(headings[-1] + leg.turn * u / leg.length)
        else:
            per_step = free_turn(robot, gait.step_width)
            n = max(1, math.ceil(abs(leg.turn) / per_step - 1e-9))
            lengths += [0.0] * n
            headings += list(headings[-1] + leg.turn * np.arange(1, n + 1) / n)
    lengths.append(0.0)  # the trailing foot closes beside the last one
    headings.append(headings[-1])
    n = len(lengths)
    offsets = {}
    w = gait.step_width
    if legs[0].length > 1e-12:
        offsets[2] = sizing.first_lateral * w
    if legs[-1].length > 1e-12 and n >= 4:
        offsets[n - 1] = offsets.get(n - 1, 0.0) + sizing.last_lateral * w
    first_turn = legs[0].turn
    first_swing = RIGHT if first_turn < 0 else LEFT  # the foot on the turning side leads
    plan = place_footprints(lengths, headings, w, first_swing, offsets, start[:2])
    return plan.check(robot)


def _pose(name: str, pose, n: int = 3) -> np.ndarray:
    arr = np.asarray(pose, dtype=float).reshape(-1)
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise ParameterError(name, pose, f"{n} finite numbers (x m, y m, yaw rad)")
    return arr


def straight_plan(
    robot: Robot, gait: GaitDefaults, distance: float, start=(0.0, 0.0, 0.0)
) -> FootstepPlan:
    """Walk ``distance`` m straight ahead (along the start heading) from standing to standing.

    Parameters
    ----------
    robot : Robot
        The robot whose limits and sole size apply.
    gait : GaitDefaults
        Step length and width (m) and timing (s); the timing sizes the first and last steps.
    distance : float
        Path length, m, 0 < distance <= 1000.
    start : array_like
        (x, y, yaw) of the point between the standing feet at the start, world frame, m and rad.

    Returns
    -------
    FootstepPlan
        The plan, checked against the robot's limits.

    Raises
    ------
    ParameterError
        For an argument out of range.
    PlanError
        When a step would exceed the robot's limits.
    """
    distance = check_range("distance", distance, 0.0, 1000.0, low_open=True, unit="m")
    return plan_path(robot, gait, [PathLeg(distance)], _pose("start", start))


def arc_plan(
    robot: Robot, gait: GaitDefaults, distance: float, turn: float, start=(0.0, 0.0, 0.0)
) -> FootstepPlan:
    """Walk ``distance`` m of path while turning by ``turn`` rad in total (0 m: turn in place).

    Parameters
    ----------
    robot : Robot
        The robot whose limits and sole size apply.
    gait : GaitDefaults
        Step length and width (m) and timing (s); the timing sizes the first and last steps.
    distance : float
        Path length, m, 0 <= distance <= 1000.
    turn : float
        Total heading change, rad, positive to the left, ``|turn| <= 4 pi``.
    start : array_like
        (x, y, yaw) of the point between the standing feet at the start, world frame, m and rad.

    Returns
    -------
    FootstepPlan
        The plan, checked against the robot's limits.

    Raises
    ------
    ParameterError
        For an argument out of range.
    PlanError
        When a step would exceed the robot's limits.
    """
    distance = check_range("distance", distance, 0.0, 1000.0, unit="m")
    turn = check_range("turn", turn, -4 * math.pi, 4 * math.pi, unit="rad")
    return plan_path(robot, gait, [PathLeg(distance, turn)], _pose("start", start))


def goal_plan(robot: Robot, gait: GaitDefaults, goal, start=(0.0, 0.0, 0.0)) -> FootstepPlan:
    """Walk to a goal pose: turn toward it, walk straight, turn to its heading (each part as needed).

    Parameters
    ----------
    robot : Robot
        The robot whose limits and sole size apply.
    gait : GaitDefaults
        Step length and width (m) and timing (s); the timing sizes the first and last steps.
    goal, start : array_like
        (x, y, yaw) of the point between the feet at the end and at the start, world frame, m and rad.

    Returns
    -------
    FootstepPlan
        The plan, checked against the robot's limits.

    Raises
    ------
    ParameterError
        For an argument out of range.
    PlanError
        When a step would exceed the robot's limits.
    """
    return waypoint_plan(
        robot, gait, [_pose("goal", goal)[:2]], final_yaw=_pose("goal", goal)[2], start=start
    )


def waypoint_plan(
    robot: Robot,
    gait: GaitDefaults,
    waypoints,
    final_yaw: float | None = None,
    start=(0.0, 0.0, 0.0),
) -> FootstepPlan:
    """Walk through (x, y) waypoints, turning in place toward each, then turn to ``final_yaw``.

    Parameters
    ----------
    robot : Robot
        The robot whose limits and sole size apply.
    gait : GaitDefaults
        Step length and width (m) and timing (s); the timing sizes the first and last steps.
    waypoints : array_like
        (k, 2) points to pass between the feet, world frame, m.
    final_yaw : float, optional
        Heading at the end, rad; ``None``: keep the heading of the last straight piece.
    start : array_like
        (x, y, yaw) of the point between the standing feet at the start, world frame, m and rad.

    Returns
    -------
    FootstepPlan
        The plan, checked against the robot's limits.

    Raises
    ------
    ParameterError
        For an argument out of range.
    PlanError
        When a step would exceed the robot's limits.
    """
    start = _pose("start", start)
    pts = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    if len(pts) == 0 or not np.all(np.isfinite(pts)):
        raise ParameterError("waypoints", waypoints, "one or more finite (x, y) points, m")
    legs: list[PathLeg] = []
    here, heading = start[:2], float(start[2])
    for p in pts:
        d = p - here
        dist = float(np.hypot(*d))
        if dist > 1e-9:
            bearing = math.atan2(d[1], d[0])
            legs.append(PathLeg(0.0, float(wrap(bearing - heading))))
            legs.append(PathLeg(dist, 0.0))
            heading = bearing
        here = p
    if final_yaw is not None:
        legs.append(PathLeg(0.0, float(wrap(final_yaw - heading))))
    return plan_path(robot, gait, legs, start)
