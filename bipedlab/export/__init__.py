"""A walk out of bipedlab, to a robot's stack: ROS 2 bags and servo-rate joint tables.

* :mod:`~bipedlab.export.series` — :class:`WalkSeries`: a plan (:func:`planned_series`) or a MuJoCo
  walk as measured (:func:`measured_series`), as arrays the exporters write.
* :mod:`~bipedlab.export.ros2_bag` — :func:`write_bag`: ``trajectory_msgs/JointTrajectory``,
  ``sensor_msgs/JointState`` and the CoM, ZMP (or CoP) and feet as ``geometry_msgs``, with the
  pure-Python ``rosbags`` library (optional extra ``export``); :func:`read_bag` reads one back.
* :mod:`~bipedlab.export.joint_table` — :func:`resample_joints` / :func:`write_joint_table`: the
  joint angles every servo period (default the OP3's 8 ms) in rad, degrees or servo ticks, as CSV.
* :mod:`~bipedlab.export.formats` — :func:`export_walk`: either format by name (:data:`FORMATS`).
* :mod:`~bipedlab.export.files` — atomic writes that never replace a file bipedlab did not write.
"""

from bipedlab.export.formats import FORMATS, check_export, export_walk
from bipedlab.export.joint_table import (
    DEFAULT_PERIOD,
    UNITS,
    JointTable,
    read_joint_table,
    resample_joints,
    write_joint_table,
)
from bipedlab.export.ros2_bag import read_bag, write_bag
from bipedlab.export.series import WalkSeries, measured_series, planned_series

__all__ = [
    "DEFAULT_PERIOD",
    "FORMATS",
    "UNITS",
    "JointTable",
    "WalkSeries",
    "check_export",
    "export_walk",
    "measured_series",
    "planned_series",
    "read_bag",
    "read_joint_table",
    "resample_joints",
    "write_bag",
    "write_joint_table",
]
