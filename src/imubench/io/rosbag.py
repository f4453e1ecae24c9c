"""ROS 1 and ROS 2 bags, through ``rosbags`` (``FILE.bag#/topic`` or ``BAG_FOLDER#/topic``).

Every topic of a supported type is a stream named after the topic; times are the messages'
header stamps (the device's own clock), not the bag's receive times:

=================================  ==========================================================
message                            stream
=================================  ==========================================================
``sensor_msgs/Imu``                an :class:`ImuSeries` (rad/s, m/s^2; in ``header.frame_id``),
                                   with the field of a ``sensor_msgs/MagneticField`` topic of
                                   the same frame (tesla -> microtesla; interpolated onto the
                                   IMU's stamps where they differ, and flagged); and, where the
                                   driver fills ``orientation`` (covariance[0] != -1), an
                                   :class:`AttitudeSeries` ``TOPIC/orientation``
``sensor_msgs/MagneticField``      (joined to the IMU above)
``geometry_msgs/PoseStamped``      an :class:`AttitudeSeries`: ``q_{frame_id, topic}``
``geometry_msgs/TransformStamped`` an :class:`AttitudeSeries`: ``q_{frame_id, child_frame_id}``
                                   (vicon_bridge)
``nav_msgs/Odometry``              an :class:`AttitudeSeries`: ``q_{frame_id, child_frame_id}``
=================================  ==========================================================

ROS quaternions are ``x, y, z, w``; imubench's are ``w, x, y, z``. Positions are not read
(imubench scores attitude).
"""

from __future__ import annotations

import os
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.io.format import Format

NAME = "ros-bag"
IMU = "sensor_msgs/msg/Imu"
MAG = "sensor_msgs/msg/MagneticField"
POSES = {"geometry_msgs/msg/PoseStamped": "pose", "geometry_msgs/msg/TransformStamped": "transform",
         "nav_msgs/msg/Odometry": "odometry"}
SUPPORTED = (IMU, MAG, *POSES)


def is_bag(path: str | os.PathLike[str]) -> bool:
    """A ROS 1 bag file (``#ROSBAG V2.0``) or a ROS 2 bag folder (``metadata.yaml``)."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return sniff_bytes(p.read_bytes()[:16]) if p.is_file() else False


def sniff_bytes(head: bytes) -> bool:
    return head.startswith(b"#ROSBAG V2.0")


def _stamp(msg: Any) -> float:
    return float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)


def _wxyz(q: Any) -> list[float]:
    return [q.w, q.x, q.y, q.z]


def _vec(v: Any) -> list[float]:
    return [v.x, v.y, v.z]


def read(path: str | os.PathLike[str]) -> Recording:
    """Every supported topic of the bag as a stream named after the topic (see the module's table)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    p = Path(path)
    rows: dict[str, list[tuple]] = defaultdict(list)
    types: dict[str, str] = {}
    try:
        with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            wanted = [c for c in reader.connections if c.msgtype in SUPPORTED]
            if not wanted:
                have = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
                raise ImubenchError(f"no topic of a type imubench reads ({', '.join(SUPPORTED)}); the bag has {have}", source=p)
            for conn, _, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, conn.msgtype)
                types[conn.topic] = conn.msgtype
                rows[conn.topic].append(_row(conn.msgtype, msg))
    except ImubenchError:
        raise
    except Exception as err:  # rosbags raises its own errors (and OSError, KeyError, ...) for a damaged bag
        detail = " ".join(str(err).split())[:300]  # one line: rosbags quotes whole message definitions
        raise ImubenchError(f"not a readable ROS bag: {type(err).__name__}: {detail}", source=p) from None
    streams: dict[str, Any] = {}
    findings: list[dict[str, str]] = []
    mags = {topic: _sorted(rows[topic], f"{p}#{topic}") for topic, t in types.items() if t == MAG}
    for topic, msgtype in types.items():
        source = f"{p}#{topic}"
        data = _sorted(rows[topic], source)
        if msgtype == IMU:
            t = np.array([r[0] for r in data])
            frame = data[0][1] or topic.strip("/").replace("/", "_")
            mag = _field_for(frame, t, mags, findings=findings, topic=topic)
            streams[topic] = ImuSeries(t, [r[2] for r in data], [r[3] for r in data], mag, frame=frame, source=source, clock=topic)
            with_q = [r for r in data if r[5]]
            if with_q:
                streams[f"{topic}/orientation"] = AttitudeSeries(
                    [r[0] for r in with_q], [r[4] for r in with_q], parent=f"{frame}_earth", child=frame, source=f"{source}/orientation",
                    clock=topic)
        elif msgtype in POSES:
            parent = data[0][1] or "world"
            child = data[0][2] or topic.strip("/").replace("/", "_")
            streams[topic] = AttitudeSeries([r[0] for r in data], [r[3] for r in data], parent=parent, child=child, source=source,
                                            clock=topic)
    meta: dict[str, Any] = {"topics": dict(types)}
    if findings:
        meta["findings"] = findings
    return Recording(streams, metadata=meta, source=str(p))


def _row(msgtype: str, msg: Any) -> tuple:
    if msgtype == IMU:
        has_q = bool(msg.orientation_covariance[0] != -1.0)
        return (_stamp(msg), msg.header.frame_id, _vec(msg.angular_velocity), _vec(msg.linear_acceleration), _wxyz(msg.orientation), has_q)
    if msgtype == MAG:
        return (_stamp(msg), msg.header.frame_id, [1e6 * v for v in _vec(msg.magnetic_field)])
    kind = POSES[msgtype]
    if kind == "pose":
        return (_stamp(msg), msg.header.frame_id, "", _wxyz(msg.pose.orientation))
    if kind == "transform":
        return (_stamp(msg), msg.header.frame_id, msg.child_frame_id, _wxyz(msg.transform.rotation))
    return (_stamp(msg), msg.header.frame_id, msg.child_frame_id, _wxyz(msg.pose.pose.orientation))


def _sorted(rows: list[tuple], source: str) -> list[tuple]:
    """The messages in stamp order (a bag stores them in arrival order); a repeated stamp is an error."""
    out = sorted(rows, key=lambda r: r[0])
    t = np.array([r[0] for r in out])
    same = np.flatnonzero(np.diff(t) == 0)
    if len(same):
        raise ImubenchError(f"two messages carry the same header stamp {t[same[0]]!r} s: expected one per stamp", source=source,
                            sample=int(same[0]) + 1)
    return out


def _field_for(frame: str, t: np.ndarray, mags: dict[str, list[tuple]], *, findings: list, topic: str):
    """The field (uT) of the MagneticField topic in ``frame`` (or the only one) on the IMU's stamps, or None."""
    candidates = [m for m, data in mags.items() if data and data[0][1] == frame] or (list(mags) if len(mags) == 1 else [])
    if len(candidates) != 1:
        return None
    data = mags[candidates[0]]
    tm = np.array([r[0] for r in data])
    field = np.array([r[2] for r in data], dtype=float)
    if len(tm) == len(t) and np.array_equal(tm, t):
        return field
    findings.append({"check": "interpolated", "message": f"the field of {candidates[0]} is interpolated onto the stamps of {topic} "
                     "(they differ); held at its first and last value outside its span"})
    return np.column_stack([np.interp(t, tm, field[:, k]) for k in range(3)])


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(NAME, read, False, lambda probe: is_bag(probe.path) if probe.is_dir else sniff_bytes(probe.head), None, None, (".bag",),
                "a ROS 1 bag (a ROS 2 bag is a folder)", "a ROS 2 bag (with metadata.yaml)")
