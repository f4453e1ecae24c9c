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
(imubench scores attitude). A topic whose messages all have one length is read in bulk, at byte offsets
found in its first message and checked against rosbags' deserialisation of five of them (a BROAD-sized
bag in 0.6 s instead of 5 s, bench/results/rosbag_read.md); any other is deserialised message by message.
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
    raws: dict[str, list[bytes]] = defaultdict(list)
    types: dict[str, str] = {}
    try:
        with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            wanted = [c for c in reader.connections if c.msgtype in SUPPORTED]
            if not wanted:
                have = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
                raise ImubenchError(f"no topic of a type imubench reads ({', '.join(SUPPORTED)}); the bag has {have}", source=p)
            for conn, _, raw in reader.messages(connections=wanted):
                types[conn.topic] = conn.msgtype
                raws[conn.topic].append(raw)
            columns = {topic: _decode(types[topic], raws[topic], reader.deserialize) for topic in types}
    except ImubenchError:
        raise
    except Exception as err:  # rosbags raises its own errors (and OSError, KeyError, ...) for a damaged bag
        detail = " ".join(str(err).split())[:300]  # one line: rosbags quotes whole message definitions
        raise ImubenchError(f"not a readable ROS bag: {type(err).__name__}: {detail}", source=p) from None
    streams: dict[str, Any] = {}
    findings: list[dict[str, str]] = []
    mags = {topic: _sorted(columns[topic], f"{p}#{topic}") for topic, t in types.items() if t == MAG}
    for topic, msgtype in types.items():
        if msgtype == MAG:  # a field is read with its IMU (_field_for), already sorted
            continue
        source = f"{p}#{topic}"
        data = _sorted(columns[topic], source)
        if msgtype == IMU:
            t = data["t"]
            frame = data["frame"] or topic.strip("/").replace("/", "_")
            mag = _field_for(frame, t, mags, findings=findings, topic=topic)
            streams[topic] = ImuSeries(t, data["gyr"], data["acc"], mag, frame=frame, source=source, clock=topic)
            with_q = data["has_q"]
            if with_q.any():
                streams[f"{topic}/orientation"] = AttitudeSeries(
                    t[with_q], data["q"][with_q], parent=f"{frame}_earth", child=frame, source=f"{source}/orientation", clock=topic)
        elif msgtype in POSES:
            parent = data["frame"] or "world"
            child = data["child"] or topic.strip("/").replace("/", "_")
            streams[topic] = AttitudeSeries(data["t"], data["q"], parent=parent, child=child, source=source, clock=topic)
    meta: dict[str, Any] = {"topics": dict(types)}
    if findings:
        meta["findings"] = findings
    return Recording(streams, metadata=meta, source=str(p))


def _columns(msgtype: str, msgs: list[Any]) -> dict[str, Any]:
    """The values imubench reads from messages of one type, as arrays (``t``: header stamps, seconds), and the
    first message's frames (``frame``, ``child``)."""
    first = msgs[0]
    out: dict[str, Any] = {"t": np.array([_stamp(m) for m in msgs]), "frame": first.header.frame_id, "child": ""}
    if msgtype == IMU:
        out |= {"gyr": np.array([_vec(m.angular_velocity) for m in msgs]), "acc": np.array([_vec(m.linear_acceleration) for m in msgs]),
                "q": np.array([_wxyz(m.orientation) for m in msgs]),
                "has_q": np.array([m.orientation_covariance[0] != -1.0 for m in msgs], dtype=bool)}
    elif msgtype == MAG:
        out["field_T"] = np.array([_vec(m.magnetic_field) for m in msgs])
        out["mag"] = 1e6 * out["field_T"]
    else:
        kind = POSES[msgtype]
        quat = {"pose": lambda m: m.pose.orientation, "transform": lambda m: m.transform.rotation,
                "odometry": lambda m: m.pose.pose.orientation}[kind]
        out["q"] = np.array([_wxyz(quat(m)) for m in msgs])
        out["child"] = "" if kind == "pose" else first.child_frame_id
    return out


#: Where a message's values lie, in float64s from its orientation quaternion (x, y, z, w) or, for MagneticField,
#: from its field vector: the same in ROS 1 and ROS 2 (CDR) serialisation, whose float64 fields follow one another
#: unpadded once aligned; the stamp's seconds and nanoseconds are the 32-bit words at bytes 4 and 8 of both.
_LAYOUT = {IMU: {"q": (0, 4), "cov0": (4, 1), "gyr": (13, 3), "acc": (25, 3)}, MAG: {"mag": (0, 3)}}


def _decode(msgtype: str, raws: list[bytes], deserialize: Any) -> dict[str, Any]:
    """:func:`_columns` of a topic's raw messages: read in bulk where every message has one length and the layout
    found in the first holds for others (checked against rosbags' own deserialisation of the first, the last and
    three between); else each message deserialised (the slow path)."""
    n = len(raws)
    probes = sorted({0, n - 1, n // 2, n // 3, (2 * n) // 3})
    probed = _columns(msgtype, [deserialize(raws[k], msgtype) for k in probes])
    size = len(raws[0])
    if n >= 8 and all(len(r) == size for r in raws):
        block = np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(n, size)
        bulk = _bulk(msgtype, block, raws[0], probed)
        if bulk is not None and all(_same(bulk[k][probes], probed[k]) for k in bulk):
            return bulk | {"frame": probed["frame"], "child": probed["child"]}
    return _columns(msgtype, [deserialize(r, msgtype) for r in raws])


def _same(a: Any, b: Any) -> bool:
    return bool(np.array_equal(np.asarray(a), np.asarray(b)))


def _bulk(msgtype: str, block: np.ndarray, first: bytes, probed: dict[str, Any]) -> dict[str, Any] | None:
    """The topic's columns read at fixed byte offsets of ``block`` (n messages x their length), the offsets found
    by searching the first message for its own quaternion (or field) as rosbags decoded it; None unless found once."""
    values = probed["field_T"][0] if msgtype == MAG else probed["q"][0][[1, 2, 3, 0]]  # as serialised: x, y, z, w
    anchor = np.asarray(values, dtype="<f8").tobytes()
    starts = [k for k in range(len(first) - len(anchor) + 1) if first.startswith(anchor, k)]
    if len(starts) != 1:
        return None
    base, width = starts[0], block.shape[1]

    def f8(start: int, count: int) -> np.ndarray:
        lo = base + 8 * start
        if lo + 8 * count > width:
            raise ValueError("past the message's end")
        return np.ascontiguousarray(block[:, lo: lo + 8 * count]).view("<f8").reshape(-1, count)

    try:
        words = np.ascontiguousarray(block[:, 4:12]).view("<u4")
        out: dict[str, Any] = {"t": words[:, 0].astype(np.float64) + 1e-9 * words[:, 1].astype(np.float64)}
        if msgtype == IMU:
            out |= {"q": f8(*_LAYOUT[IMU]["q"])[:, [3, 0, 1, 2]], "gyr": f8(*_LAYOUT[IMU]["gyr"]), "acc": f8(*_LAYOUT[IMU]["acc"]),
                    "has_q": f8(*_LAYOUT[IMU]["cov0"])[:, 0] != -1.0}
        elif msgtype == MAG:
            out["field_T"] = f8(*_LAYOUT[MAG]["mag"])
            out["mag"] = 1e6 * out["field_T"]
        else:
            out["q"] = f8(0, 4)[:, [3, 0, 1, 2]]
    except ValueError:
        return None
    return out


def _sorted(columns: dict[str, Any], source: str) -> dict[str, Any]:
    """The messages in stamp order (a bag stores them in arrival order); a repeated stamp is an error."""
    order = np.argsort(columns["t"], kind="stable")
    out = {k: (v[order] if isinstance(v, np.ndarray) else v) for k, v in columns.items()}
    same = np.flatnonzero(np.diff(out["t"]) == 0)
    if len(same):
        raise ImubenchError(f"two messages carry the same header stamp {out['t'][same[0]]!r} s: expected one per stamp", source=source,
                            sample=int(same[0]) + 1)
    return out


def _field_for(frame: str, t: np.ndarray, mags: dict[str, dict[str, Any]], *, findings: list, topic: str):
    """The field (uT) of the MagneticField topic in ``frame`` (or the only one) on the IMU's stamps, or None."""
    candidates = [m for m, data in mags.items() if data["frame"] == frame] or (list(mags) if len(mags) == 1 else [])
    if len(candidates) != 1:
        return None
    data = mags[candidates[0]]
    tm, field = data["t"], data["mag"]
    if len(tm) == len(t) and np.array_equal(tm, t):
        return field
    findings.append({"check": "interpolated", "message": f"the field of {candidates[0]} is interpolated onto the stamps of {topic} "
                     "(they differ); held at its first and last value outside its span"})
    return np.column_stack([np.interp(t, tm, field[:, k]) for k in range(3)])


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=False,
                detect=lambda probe: is_bag(probe.path) if probe.is_dir else sniff_bytes(probe.head),
                write=None,
                series_type=None,
                suffixes=(".bag",),
                describes="a ROS 1 bag (a ROS 2 bag is a folder)",
                folder_describes="a ROS 2 bag (with metadata.yaml)")
