"""Write a demonstration as a ROS bag with ``rosbags``' own writers (no ROS install).

The inverse of :mod:`kinesym.importers.rosbag`: a ``sensor_msgs/msg/JointState`` topic and,
optionally, an object topic (``geometry_msgs/msg/PointStamped``, ``PoseStamped`` or
``std_msgs/msg/Float64MultiArray``). Used to export kinesym demonstrations for ROS tools and
to make real bags of every format for the importer's tests and benchmark.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from kinesym.errors import InvalidParameterError

#: ``fmt`` values: ROS 1 ``.bag``, ROS 2 sqlite3 (``.db3``) and ROS 2 MCAP bag directories.
BAG_FORMATS = ("ros1", "sqlite3", "mcap")
OBJECT_TYPES = ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/PoseStamped", "std_msgs/msg/Float64MultiArray")


def _typestore(fmt: str):  # -> rosbags Typestore
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)


def _header(ts, stamp_ns: int, seq: int, frame_id: str, ros1: bool):
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    time = ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    if ros1:
        return ts.types["std_msgs/msg/Header"](seq=seq, stamp=time, frame_id=frame_id)
    return ts.types["std_msgs/msg/Header"](stamp=time, frame_id=frame_id)


def _object_message(ts, msgtype: str, header, value: np.ndarray):
    if msgtype == "std_msgs/msg/Float64MultiArray":
        layout = ts.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        return ts.types[msgtype](layout=layout, data=np.asarray(value, dtype=np.float64))
    point = ts.types["geometry_msgs/msg/Point"](x=float(value[0]), y=float(value[1]), z=float(value[2]))
    if msgtype == "geometry_msgs/msg/PointStamped":
        return ts.types[msgtype](header=header, point=point)
    quat = ts.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    return ts.types[msgtype](header=header, pose=ts.types["geometry_msgs/msg/Pose"](position=point, orientation=quat))


def write_demo_bag(
    path: str | os.PathLike[str],
    t_s: np.ndarray,
    joint_names: Sequence[str],
    positions: np.ndarray,
    *,
    fmt: str = "mcap",
    joints_topic: str = "/joint_states",
    object_topic: str = "/object",
    object_type: str | None = None,
    object_t_s: np.ndarray | None = None,
    object_values: np.ndarray | None = None,
    t0_ns: int = 1_700_000_000_000_000_000,
    velocities: np.ndarray | None = None,
) -> Path:
    """Write one demonstration as a bag of format ``fmt``.

    Parameters
    ----------
    path : path
        A ``.bag`` file for ``"ros1"``; a bag directory (must not exist) for ``"sqlite3"``/``"mcap"``.
    t_s : ndarray, shape (T,)
        Joint-state times in seconds since ``t0_ns``; header stamps and bag times.
    joint_names : sequence of str, length J
    positions : ndarray, shape (T, J)
        Radians.
    object_type : str, optional
        One of :data:`OBJECT_TYPES`; with ``object_t_s`` (M,) and ``object_values`` (M, k)
        (k = 3 for the point/pose types).
    velocities : ndarray, shape (T, J), optional
        Written to ``velocity`` (else empty).

    Returns
    -------
    Path
        The bag path.
    """
    if fmt not in BAG_FORMATS:
        raise InvalidParameterError(f"bag format must be one of {BAG_FORMATS}, got {fmt!r}")
    if object_type is not None and object_type not in OBJECT_TYPES:
        raise InvalidParameterError(f"object_type must be one of {OBJECT_TYPES}, got {object_type!r}")
    path = Path(path)
    ts = _typestore(fmt)
    ros1 = fmt == "ros1"
    serialize = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    stamps = t0_ns + np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)
    positions = np.asarray(positions, dtype=np.float64)
    state_type = "sensor_msgs/msg/JointState"
    records: list[tuple[int, int, bytes]] = []  # (bag time, connection index, data)
    empty = np.zeros(0, dtype=np.float64)
    for i, stamp in enumerate(stamps):
        msg = ts.types[state_type](header=_header(ts, stamp, i, "", ros1), name=list(joint_names),
                                   position=positions[i],
                                   velocity=empty if velocities is None else np.asarray(velocities[i], float),
                                   effort=empty)
        records.append((int(stamp), 0, bytes(serialize(msg, state_type))))
    if object_type is not None:
        assert object_t_s is not None and object_values is not None
        obj_stamps = t0_ns + np.round(np.asarray(object_t_s, dtype=float) * 1e9).astype(np.int64)
        for i, (stamp, value) in enumerate(zip(obj_stamps, np.asarray(object_values, float), strict=True)):
            msg = _object_message(ts, object_type, _header(ts, stamp, i, "world", ros1), value)
            records.append((int(stamp), 1, bytes(serialize(msg, object_type))))
    records.sort(key=lambda r: r[0])
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        writer = Writer1(path)
    else:
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as Writer2

        plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
    with writer:
        conns = [writer.add_connection(joints_topic, state_type, typestore=ts)]
        if object_type is not None:
            conns.append(writer.add_connection(object_topic, object_type, typestore=ts))
        for stamp, idx, data in records:
            writer.write(conns[idx], stamp, data)
    return path
