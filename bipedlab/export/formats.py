"""One entry point for every export format: :func:`export_walk` (what the CLI commands call)."""

from __future__ import annotations

import os
from pathlib import Path

from bipedlab._io import check_owned
from bipedlab.errors import ParameterError
from bipedlab.export.joint_table import (
    DEFAULT_PERIOD,
    check_period,
    check_units,
    is_joint_table,
    resample_joints,
    write_joint_table,
)
from bipedlab.export.ros2_bag import is_bipedlab_bag, write_bag
from bipedlab.export.series import WalkSeries

FORMATS = ("ros2-bag", "joint-table")
"""Export formats (a URDF of the robot comes from ``Robot.to_urdf``, not from a walk)."""


def check_format(fmt: str, option: str = "format") -> str:
    """Check an export format name.

    Parameters
    ----------
    fmt : str
        A name from :data:`FORMATS`; case and surrounding spaces are ignored.
    option : str
        The keyword (or option) named in the error.

    Returns
    -------
    str
        The format, lower case.

    Raises
    ------
    ParameterError
        For any other name.
    """
    f = str(fmt).strip().lower()
    if f not in FORMATS:
        raise ParameterError(option, fmt, " or ".join(FORMATS))
    return f


def check_export(
    path: str | os.PathLike,
    fmt: str,
    robot: str,
    *,
    period: float = DEFAULT_PERIOD,
    units: str = "rad",
    servo=None,
    options: tuple[str, str, str, str] = ("out", "format", "period", "units"),
) -> str:
    """Check an export before any work is done.

    Parameters
    ----------
    path : path-like
        Where the export will go; it must be new or an export bipedlab wrote, in an existing folder.
    fmt : str
        One of :data:`FORMATS`.
    robot : str
        The robot's name.
    period : float
        Servo period of a joint table, s (checked only for ``joint-table``).
    units : str
        Units of a joint table: ``rad``, ``deg`` or ``ticks`` (checked only for ``joint-table``).
    servo : bipedlab.lipm.profile.ServoUnits, optional
        The servo's units, which ``ticks`` need (the robot profile's ``export``).
    options : tuple of str
        The names of the path, format, period and units options, used in the errors.

    Returns
    -------
    str
        The format, lower case.

    Raises
    ------
    ParameterError
        Naming the option at fault.
    """
    path_opt, fmt_opt, period_opt, units_opt = options
    fmt = check_format(fmt, fmt_opt)
    if fmt == "joint-table":
        check_period(period, period_opt)
        check_units(units, robot, servo, units_opt)
    check_owned(path_opt, path, is_bipedlab_bag if fmt == "ros2-bag" else is_joint_table)
    return fmt


def export_walk(
    series: WalkSeries,
    path: str | os.PathLike,
    fmt: str,
    *,
    period: float = DEFAULT_PERIOD,
    units: str = "rad",
    servo=None,
    option: str = "out",
) -> dict:
    """Write ``series`` at ``path`` in format ``fmt`` (:data:`FORMATS`).

    Parameters
    ----------
    series : WalkSeries
    path : path-like
        A bag folder (``ros2-bag``) or a CSV file (``joint-table``); an existing one is replaced
        only if bipedlab wrote it.
    fmt : str
        ``ros2-bag`` or ``joint-table``.
    period : float
        Servo period of a joint table, s.
    units : str
        Units of a joint table: ``rad``, ``deg`` or ``ticks``.
    servo : bipedlab.lipm.profile.ServoUnits, optional
        The servo's units, which ``ticks`` need (the robot profile's ``export``).
    option : str
        The option named in errors about ``path``.

    Returns
    -------
    dict
        What was written: ``format``, ``path``, ``source``, ``robot``, ``samples`` (rows or
        trajectory points), and ``period``/``units`` for a joint table.
    """
    fmt = check_format(fmt)
    info = {"format": fmt, "path": str(path), "source": series.source, "robot": series.robot}
    if fmt == "ros2-bag":
        write_bag(series, path, option=option)
        return {**info, "samples": series.n_samples}
    table = resample_joints(
        series, check_period(period), check_units(units, series.robot, servo), servo
    )
    write_joint_table(table, Path(path), option=option)
    return {**info, "samples": len(table.time), "period": table.period, "units": table.units}
