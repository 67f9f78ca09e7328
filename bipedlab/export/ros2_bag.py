"""A walk as a ROS 2 bag, written with the pure-Python ``rosbags`` library (no ROS install needed).

Layout (rosbag2 format version 8, sqlite3 storage, CDR messages of the ROS 2 Jazzy type store, which
Iron and newer read; every stamp is ``start + t``, ns, with ``t`` the walk time of the sample):

``/joint_trajectory`` — ``trajectory_msgs/msg/JointTrajectory``, one message at ``start``
    The whole walk, as a ``joint_trajectory_controller`` takes it: the robot's own joint names (OP3:
    ``l_hip_yaw ... r_ank_roll``, its MJCF's), one point per sample with ``positions`` (rad),
    ``velocities`` (rad/s), ``effort`` (N m, measured walks only, else empty) and
    ``time_from_start``.
``/joint_states`` — ``sensor_msgs/msg/JointState``, one per sample
    The same positions, velocities and efforts as a stream: with ``robot_state_publisher`` and the
    robot's URDF, RViz shows the robot walking.
``/walk/com`` — ``geometry_msgs/msg/PointStamped``, one per sample
    The CoM, m.
``/walk/zmp`` (a plan) or ``/walk/cop`` (a MuJoCo walk) — ``geometry_msgs/msg/PointStamped``
    The planned ZMP, or the measured centre of pressure where one was measured (every 10 ms while a
    sole is loaded), z = 0, m.
``/walk/left_foot``, ``/walk/right_foot`` — ``geometry_msgs/msg/PoseStamped``, one per sample
    Position (the planned sole point below the ankle, or the measured ankle centre), m, and the
    heading as a quaternion about +z (w = cos(yaw/2), z = sin(yaw/2)).

Every geometry message has ``frame_id`` :data:`FRAME` (the pattern's world frame: x forward, y left,
z up). The bag's ``custom_data`` holds ``bipedlab_export`` (what was exported: robot, source) so
bipedlab recognises its own bags and never overwrites another one (:mod:`bipedlab.export.files`).
:func:`read_bag` reads a bag back into arrays with the same library.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from bipedlab._io import write_owned_folder
from bipedlab.errors import OptionalDependencyError
from bipedlab.export.series import WalkSeries

FRAME = "world"
"""``frame_id`` of the CoM, ZMP/CoP and feet messages."""

TRAJECTORY_TOPIC = "/joint_trajectory"
JOINT_STATES_TOPIC = "/joint_states"
COM_TOPIC = "/walk/com"
FOOT_TOPICS = ("/walk/left_foot", "/walk/right_foot")
MARKER_KEY = "bipedlab_export"
"""Key of the bag's ``custom_data`` entry that marks a bag bipedlab wrote."""

BAG_VERSION = 8
"""rosbag2 metadata version written (Iron, Jazzy)."""

_POINT = "geometry_msgs/msg/PointStamped"
_POSE = "geometry_msgs/msg/PoseStamped"
_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
_STATE = "sensor_msgs/msg/JointState"


def _rosbags():
    try:
        from rosbags.rosbag2 import Reader, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise OptionalDependencyError("rosbags", "export", "Writing a ROS 2 bag") from None
    return Reader, Writer, get_typestore(Stores.ROS2_JAZZY)


def zmp_topic(series: WalkSeries) -> str:
    """The topic of the series' ZMP stream.

    Parameters
    ----------
    series : WalkSeries
        A planned or measured walk.

    Returns
    -------
    str
        ``/walk/zmp`` for a plan, ``/walk/cop`` for a measured walk (the centre of pressure).
    """
    return f"/walk/{series.zmp_name}"


def is_bipedlab_bag(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a bag folder this module wrote (its metadata has :data:`MARKER_KEY`).

    Parameters
    ----------
    path : path-like
        Any path.

    Returns
    -------
    bool
        False also for a missing folder or unreadable metadata.
    """
    meta = Path(path) / "metadata.yaml"
    try:
        return meta.is_file() and MARKER_KEY in meta.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False


def write_bag(
    series: WalkSeries, path: str | os.PathLike, start_ns: int = 0, option: str = "out"
) -> Path:
    """Write ``series`` as a ROS 2 bag folder at ``path`` (layout: this module's docstring).

    Parameters
    ----------
    series : WalkSeries
        From :func:`~bipedlab.export.series.planned_series` or
        :func:`~bipedlab.export.series.measured_series`.
    path : path-like
        The bag folder to create (or replace, when bipedlab wrote it).
    start_ns : int
        Stamp of the walk's t = 0, ns since the epoch (0: bag time is walk time).
    option : str
        The option named in errors (``--out``, ``--export``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ParameterError
        ``path`` exists and bipedlab did not write it, or its folder does not exist.
    OptionalDependencyError
        ``rosbags`` is not installed (the ``export`` extra).
    """
    _, writer_cls, store = _rosbags()
    stamps = int(start_ns) + np.round(np.asarray(series.time) * 1e9).astype(np.int64)
    return write_owned_folder(
        path,
        lambda tmp: _write(series, tmp, int(start_ns), stamps, writer_cls, store),
        is_bipedlab_bag,
        option,
    )


def _write(
    series: WalkSeries, tmp: Path, start: int, stamps: np.ndarray, writer_cls, store
) -> None:
    T = store.types
    Header, Time, Duration = (
        T["std_msgs/msg/Header"],
        T["builtin_interfaces/msg/Time"],
        T["builtin_interfaces/msg/Duration"],
    )
    Point, PointStamped = T["geometry_msgs/msg/Point"], T[_POINT]
    Pose, PoseStamped, Quaternion = (
        T["geometry_msgs/msg/Pose"],
        T[_POSE],
        T["geometry_msgs/msg/Quaternion"],
    )
    empty = np.zeros(0)
    names = list(series.joint_names)

    def header(ns: int, frame: str = FRAME):
        return Header(
            stamp=Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000)),
            frame_id=frame,
        )

    def efforts(k: int) -> np.ndarray:
        return empty if series.efforts is None else np.array(series.efforts[k])

    with writer_cls(tmp, version=BAG_VERSION) as writer:
        writer.set_custom_data(MARKER_KEY, f"robot={series.robot} source={series.source}")
        conn = {
            topic: writer.add_connection(topic, kind, typestore=store)
            for topic, kind in (
                (TRAJECTORY_TOPIC, _TRAJECTORY),
                (JOINT_STATES_TOPIC, _STATE),
                (COM_TOPIC, _POINT),
                (zmp_topic(series), _POINT),
                (FOOT_TOPICS[0], _POSE),
                (FOOT_TOPICS[1], _POSE),
            )
        }

        def put(topic: str, ns: int, msg, kind: str) -> None:
            writer.write(conn[topic], int(ns), store.serialize_cdr(msg, kind))

        points = []
        for k, ns in enumerate(stamps):
            rel = int(ns) - start
            points.append(
                T["trajectory_msgs/msg/JointTrajectoryPoint"](
                    positions=np.array(series.positions[k]),
                    velocities=np.array(series.velocities[k]),
                    accelerations=empty,
                    effort=efforts(k),
                    time_from_start=Duration(sec=rel // 1_000_000_000, nanosec=rel % 1_000_000_000),
                )
            )
        put(
            TRAJECTORY_TOPIC,
            start,
            T[_TRAJECTORY](header=header(start), joint_names=names, points=points),
            _TRAJECTORY,
        )
        feet = (series.left_foot, series.right_foot)
        for k, ns in enumerate(stamps):
            put(
                JOINT_STATES_TOPIC,
                ns,
                T[_STATE](
                    header=header(ns, ""),
                    name=names,
                    position=np.array(series.positions[k]),
                    velocity=np.array(series.velocities[k]),
                    effort=efforts(k),
                ),
                _STATE,
            )
            c = series.com[k]
            put(
                COM_TOPIC,
                ns,
                PointStamped(
                    header=header(ns), point=Point(x=float(c[0]), y=float(c[1]), z=float(c[2]))
                ),
                _POINT,
            )
            z = series.zmp[k]
            if np.all(np.isfinite(z)):  # a measured CoP exists only where a sole was loaded
                put(
                    zmp_topic(series),
                    ns,
                    PointStamped(
                        header=header(ns), point=Point(x=float(z[0]), y=float(z[1]), z=0.0)
                    ),
                    _POINT,
                )
            for topic, foot in zip(FOOT_TOPICS, feet):
                f = foot[k]
                half = 0.5 * float(f[3])
                put(
                    topic,
                    ns,
                    PoseStamped(
                        header=header(ns),
                        pose=Pose(
                            position=Point(x=float(f[0]), y=float(f[1]), z=float(f[2])),
                            orientation=Quaternion(
                                x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)
                            ),
                        ),
                    ),
                    _POSE,
                )


def _ns(stamp) -> int:
    """A ``builtin_interfaces`` Time or Duration in ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def read_bag(path: str | os.PathLike) -> dict:
    """Read a bag written by :func:`write_bag` into arrays (the inverse, for checks and tools).

    Parameters
    ----------
    path : path-like
        The bag folder.

    Returns
    -------
    dict
        ``joint_names`` (list), ``trajectory_stamp`` (ns), ``time_from_start`` (n,) ns,
        ``positions``/``velocities`` (n, J) and ``effort`` (n, J) or None from
        ``/joint_trajectory``; for ``/joint_states``, ``/walk/com``, ``/walk/zmp`` or ``/walk/cop``,
        and each foot topic a dict with ``stamp`` (m,) ns (header stamps) and ``log_time`` (m,) ns
        (bag times), plus ``position`` (m, J) for the joint states, ``point`` (m, 3) for the points,
        ``position`` (m, 3) and ``yaw`` (m,) rad for the feet; ``custom`` is the marker text.

    Raises
    ------
    OptionalDependencyError
        If ``rosbags`` is not installed (the ``export`` extra).
    """
    reader_cls, _, store = _rosbags()
    out: dict = {}
    streams: dict[str, dict[str, list]] = {}
    with reader_cls(Path(path)) as reader:
        for connection, log_time, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            topic = connection.topic
            if topic == TRAJECTORY_TOPIC:
                out["joint_names"] = list(msg.joint_names)
                out["trajectory_stamp"] = _ns(msg.header.stamp)
                out["time_from_start"] = np.array([_ns(p.time_from_start) for p in msg.points])
                out["positions"] = np.array([p.positions for p in msg.points])
                out["velocities"] = np.array([p.velocities for p in msg.points])
                eff = [p.effort for p in msg.points]
                out["effort"] = np.array(eff) if len(eff) and len(eff[0]) else None
                continue
            s = streams.setdefault(topic, {"stamp": [], "log_time": []})
            s["stamp"].append(_ns(msg.header.stamp))
            s["log_time"].append(log_time)
            if connection.msgtype == _STATE:
                s.setdefault("position", []).append(np.array(msg.position))
            elif connection.msgtype == _POINT:
                s.setdefault("point", []).append([msg.point.x, msg.point.y, msg.point.z])
            else:
                p, q = msg.pose.position, msg.pose.orientation
                s.setdefault("position", []).append([p.x, p.y, p.z])
                s.setdefault("yaw", []).append(2.0 * math.atan2(q.z, q.w))
    for topic, s in streams.items():
        out[topic] = {k: np.array(v) for k, v in s.items()}
    meta = (Path(path) / "metadata.yaml").read_text(encoding="utf-8")
    out["custom"] = next(
        (line.split(":", 1)[1].strip() for line in meta.splitlines() if MARKER_KEY in line), ""
    )
    return out
