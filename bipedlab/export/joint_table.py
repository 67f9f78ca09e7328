"""A walk as a joint table at a servo period: what a robot's motion player streams, one row a cycle.

The ROBOTIS OP3 framework runs its control cycle every 8 ms (``op3_manager/config/OP3.robot``:
``control_cycle = 8``) and OP3 users are advised to play a pre-sampled motion rather than stream
joint states from Python; this is that motion. Rows are at ``t_k = k * period``,
k = 0 .. floor(T/period), T the last sample's time, each joint resampled by the not-a-knot cubic
spline through the walk's samples (:func:`bipedlab.export.series.joint_spline`): at the sample
times it returns the samples exactly, between them it errs by O(h^4 max|q''''|) for a sample
spacing h, where straight lines would err by h^2 max|q''| / 8 and step the speed at every sample.

Columns: ``time`` (s), then the robot's own leg joints in its own convention (for the OP3 the MJCF's
names ``l_hip_yaw ... r_ank_roll`` and axes: e.g. ``l_hip_yaw`` turns about -z, ``r_knee`` about -y,
as ROBOTIS's ``op3_description`` from which MuJoCo Menagerie's model comes). The first line is
``# bipedlab joint table v1`` with ``robot=``, ``source=`` (planned or measured), ``period=`` and
``units=``; the second is the column header. Units (``units=``):

``rad``
    The joint angle q, rad (17 significant digits: reads back exactly).
``deg``
    q * 180 / pi, degrees.
``ticks``
    The servo's goal position: for the OP3's Dynamixel XM430-W350, 4096 ticks a turn (0.088 deg a
    tick) with 2048 at q = 0, so ``round(2048 + q * 4096 / (2 pi))`` in 0 .. 4095 (q in [-pi, pi)).
    The ROBOTIS framework maps q > 0 with 2047/pi ticks/rad instead of 2048/pi (its XM-430
    device file: 0 rad -> 2048, +pi -> 4095): under 0.83 tick apart within the OP3's +/-2.6 rad
    joint range, less than the 0.5-tick rounding. Only robots whose profile names their servo
    (:class:`bipedlab.lipm.profile.ServoUnits`, the profile's ``[export]``) offer ticks; a table in
    ticks records the servo's units in its first line, so it reads back without the profile.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bipedlab._io import first_line_is, write_owned
from bipedlab.errors import ParameterError, check_range
from bipedlab.export.series import WalkSeries, joint_spline
from bipedlab.lipm.profile import ServoUnits

DEFAULT_PERIOD = 0.008
"""The OP3's control cycle, s."""

UNITS = ("rad", "deg", "ticks")
"""Units a joint table can be written in."""

_MAGIC = "# bipedlab joint table v1"
_owned = first_line_is(_MAGIC)


@dataclass(frozen=True, eq=False)
class JointTable:
    """Joint angles at servo cycles (m rows).

    Attributes
    ----------
    robot, source : str
        As in :class:`~bipedlab.export.series.WalkSeries`.
    period : float
        Servo period, s.
    units : str
        One of :data:`UNITS`.
    joint_names : tuple[str, ...]
    time : numpy.ndarray
        (m,) ``k * period``, s.
    values : numpy.ndarray
        (m, J) joint angles in ``units`` (integers for ticks).
    servo : ServoUnits or None
        The servo's units of a table in ticks.
    """

    robot: str
    source: str
    period: float
    units: str
    joint_names: tuple[str, ...]
    time: np.ndarray
    values: np.ndarray
    servo: ServoUnits | None = None

    def radians(self) -> np.ndarray:
        """The values as joint angles, whatever :attr:`units` they are in.

        Returns
        -------
        numpy.ndarray
            (m, J) joint angles, rad.
        """
        if self.units == "rad":
            return np.asarray(self.values, dtype=float)
        if self.units == "deg":
            return np.radians(self.values)
        return self.servo.to_radians(self.values)


def check_units(units: str, robot: str, servo: ServoUnits | None, option: str = "units") -> str:
    """Check that a joint table of ``robot`` can be written in ``units``.

    Parameters
    ----------
    units : str
        One of :data:`UNITS`; ``ticks`` only with a ``servo``. Case is ignored.
    robot : str
        The robot's name.
    servo : ServoUnits or None
        The servo's units (the robot profile's ``export``).
    option : str
        The keyword (or option) named in the error.

    Returns
    -------
    str
        The units, lower case.

    Raises
    ------
    ParameterError
        For other units (with a hint when ``ticks`` was asked of a robot without a servo model).
    """
    u = str(units).strip().lower()
    valid = UNITS if servo is not None else tuple(x for x in UNITS if x != "ticks")
    if u not in valid:
        hint = (
            ""
            if u not in UNITS
            else f"{robot}'s profile names no servo ([export] in a --profile file gives ticks)"
        )
        raise ParameterError(option, units, " or ".join(valid), hint)
    return u


def check_period(period: float, option: str = "period") -> float:
    """Check a servo period.

    Parameters
    ----------
    period : float
        The period, s; 0.5 ms <= period <= 100 ms.
    option : str
        The keyword (or option) named in the error.

    Returns
    -------
    float
        ``period``, s.

    Raises
    ------
    ParameterError
        Outside that range.
    """
    return check_range(option, period, 0.0005, 0.1, unit="s")


def resample_joints(
    series: WalkSeries,
    period: float = DEFAULT_PERIOD,
    units: str = "rad",
    servo: ServoUnits | None = None,
) -> JointTable:
    """Resample ``series``'s joint angles every ``period`` seconds (module docstring).

    Parameters
    ----------
    series : WalkSeries
    period : float
        Servo period, s (default :data:`DEFAULT_PERIOD`, the OP3's 8 ms).
    units : str
        ``rad``, ``deg`` or ``ticks`` (with a ``servo``).
    servo : ServoUnits, optional
        The servo's units (the robot profile's ``export``).

    Returns
    -------
    JointTable
    """
    period = check_period(period)
    units = check_units(units, series.robot, servo)
    n = math.floor(series.duration / period + 1e-9) + 1
    time = np.arange(n) * period
    q = joint_spline(series.time, series.positions)(time)
    values = {"rad": q, "deg": np.degrees(q)}.get(units)
    if values is None:
        values = servo.to_ticks(q)
    return JointTable(
        series.robot,
        series.source,
        period,
        units,
        tuple(series.joint_names),
        time,
        values,
        servo if units == "ticks" else None,
    )


def is_joint_table(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a joint table bipedlab wrote (its first line is the table's marker).

    Parameters
    ----------
    path : path-like
        Any path.

    Returns
    -------
    bool
        False also for a missing, unreadable or binary file.
    """
    return _owned(Path(path))


def write_joint_table(table: JointTable, path: str | os.PathLike, option: str = "out") -> Path:
    """Write ``table`` as CSV (module docstring), atomically.

    Parameters
    ----------
    table : JointTable
        The table.
    path : path-like
        The CSV file; an existing one is replaced only if bipedlab wrote it.
    option : str
        The keyword (or option) named in errors about ``path``.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ParameterError
        ``path`` exists and bipedlab did not write it, or is in a missing folder (named ``option``).
    """
    servo = ""
    if table.servo is not None:
        u = table.servo
        servo = (
            f" servo={u.model.replace(' ', '_')} ticks_per_rev={u.ticks_per_rev} center={u.center}"
            f" lowest={u.lowest} highest={u.highest}"
        )
    header = (
        f"{_MAGIC} robot={table.robot} source={table.source} period={table.period!r} "
        f"units={table.units}{servo}\n" + ",".join(("time",) + table.joint_names)
    )
    fmt = ["%.12g"] + ["%d" if table.units == "ticks" else "%.17g"] * len(table.joint_names)
    rows = np.column_stack([table.time, table.values])
    return write_owned(
        path,
        lambda tmp: np.savetxt(tmp, rows, delimiter=",", fmt=fmt, header=header, comments=""),
        is_joint_table,
        option,
    )


def read_joint_table(path: str | os.PathLike) -> JointTable:
    """Read a table written by :func:`write_joint_table`.

    Parameters
    ----------
    path : path-like
        The CSV file.

    Returns
    -------
    JointTable
        Values in the file's units (int64 for ticks).

    Raises
    ------
    ParameterError
        If the file is not a bipedlab joint table.
    """
    if not is_joint_table(path):
        raise ParameterError("path", str(path), f"a joint table (first line {_MAGIC!r})")
    with open(path, encoding="utf-8") as fh:
        meta = dict(item.split("=", 1) for item in fh.readline().split() if "=" in item)
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=2, ndmin=2)
    values = data[:, 1:]
    servo = None
    if meta["units"] == "ticks":
        values = values.astype(np.int64)
        servo = ServoUnits(
            meta["servo"].replace("_", " "),
            int(meta["ticks_per_rev"]),
            int(meta["center"]),
            int(meta["lowest"]),
            int(meta["highest"]),
        )
    return JointTable(
        meta["robot"],
        meta["source"],
        float(meta["period"]),
        meta["units"],
        tuple(names[1:]),
        data[:, 0],
        values,
        servo,
    )
