"""One ROS bag → one :class:`~kinesym.types.Demonstration`, read with ``rosbags`` (no ROS install).

Formats: ROS 1 ``.bag`` files; ROS 2 bag directories (``metadata.yaml`` + ``.db3`` or
``.mcap``) and bare ``.db3``/``.mcap`` files.

* Joints: a ``sensor_msgs/msg/JointState`` topic; ``joint_names`` selects and orders the
  joints (default: those of the first message). Messages lacking any of them (say, a
  gripper's JointState on the same topic) are skipped and counted in ``meta``.
* Object (optional): the demonstration's context dims. ``geometry_msgs/msg/PointStamped`` or
  ``PoseStamped`` give the position, 3 dims named ``x, y, z``; ``std_msgs/msg/Float64MultiArray``
  gives its k numbers, named ``obj_0 .. obj_{k-1}``. Its state at the start of the
  demonstration (the latest message at or before the first joint state, else the first), or
  with ``object_series`` a time series linearly interpolated at the joint stamps.
* Time: header stamps (``Float64MultiArray`` has no header: its bag receive time is used; if
  every joint-state stamp is zero, the joints' receive times are used too, and ``meta`` says
  so). ``t`` is seconds since the first kept joint state.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import RecordingError
from kinesym.importers.arguments import check_bag_arguments, check_joint_values
from kinesym.importers.common import check_increasing, object_at, object_values
from kinesym.importers.jointstate import decode_joint_states, select_joints
from kinesym.types import Demonstration

JOINT_STATE = "sensor_msgs/msg/JointState"
POINT_TYPES = ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/PoseStamped")
ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
#: Context names of a point or pose topic's position.
POINT_FIELDS = ("x", "y", "z")
BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def is_bag(path: Path) -> bool:
    """A ROS 1 ``.bag``, a bare ``.db3``/``.mcap``, or a ROS 2 bag directory."""
    return path.suffix.lower() in BAG_SUFFIXES or (path.is_dir() and (path / "metadata.yaml").is_file())


def _open(path: Path):  # -> an open rosbags AnyReader
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError
    from rosbags.typesys import Stores, get_typestore

    if not path.exists():
        raise RecordingError(f"bag {str(path)!r}: no such file or directory")
    if not is_bag(path):
        raise RecordingError(f"{str(path)!r} is not a ROS bag (.bag, .db3, .mcap or a directory with metadata.yaml)")
    _check_bag_files(path)
    reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
    try:
        reader.open()
    except (AnyReaderError, ReaderError, OSError, ValueError, KeyError, IndexError, TypeError, EOFError,
            UnicodeDecodeError, OverflowError, MemoryError, struct.error) as exc:
        raise RecordingError(f"bag {str(path)!r} cannot be read: {type(exc).__name__}: {exc}"[:300]) from None
    return reader


def _reader_errors() -> tuple[type[BaseException], ...]:
    """What rosbags raises on corrupt data (ROS 1 ``ReaderError``, ``AnyReaderError``, decoding errors)."""
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError

    errors: list[type[BaseException]] = [AnyReaderError, ReaderError, struct.error, EOFError, UnicodeDecodeError,
                                         IndexError, KeyError, ValueError, AssertionError, OverflowError,
                                         MemoryError]
    try:
        from rosbags.rosbag2 import ReaderError as Reader2Error
        errors.append(Reader2Error)
    except ImportError:  # pragma: no cover
        pass
    try:
        import sqlite3
        errors.append(sqlite3.Error)
    except ImportError:  # pragma: no cover
        pass
    return tuple(errors)


def _check_bag_files(path: Path) -> None:
    """A bag file, or every file of a bag directory, must be a regular file of bounded size."""
    from kinesym.safe_open import MAX_BAG_BYTES, MAX_TEXT_BYTES, check_regular

    if not path.is_dir():
        check_regular(path, limit=MAX_BAG_BYTES, what="bag", error=RecordingError)
        return
    check_regular(path / "metadata.yaml", limit=MAX_TEXT_BYTES, what="bag metadata", error=RecordingError)
    for entry in path.iterdir():
        if entry.suffix.lower() in (".db3", ".mcap"):
            check_regular(entry, limit=MAX_BAG_BYTES, what="bag file", error=RecordingError)


def _topic(reader: Any, bag: Path, topic: str, allowed: tuple[str, ...]) -> list[Any]:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        have = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections}) or ["none"]
        raise RecordingError(f"bag {str(bag)!r}: no topic {topic!r} (topics: {', '.join(have)})")
    wrong = sorted({c.msgtype for c in conns if c.msgtype not in allowed})
    if wrong:
        raise RecordingError(f"bag {str(bag)!r}, topic {topic!r}: type {wrong[0]} is not supported "
                             f"(expected {' or '.join(allowed)})")
    return conns


def _object_series(reader: Any, conns: list[Any], where: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(times ns (M,), values (M, k), time source) of the object topic."""
    stamps, values, sources = [], [], set()
    for conn, bag_ns, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        if conn.msgtype == ARRAY_TYPE:
            stamps.append(bag_ns)
            values.append(np.asarray(msg.data, dtype=float))
            sources.add("bag")
            continue
        point = msg.point if conn.msgtype == POINT_TYPES[0] else msg.pose.position
        stamps.append(int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec))
        values.append(np.array([point.x, point.y, point.z], dtype=float))
        sources.add("header")
    if not values:
        raise RecordingError(f"{where}: no messages")
    sizes = sorted({v.size for v in values})
    if len(sizes) > 1:
        raise RecordingError(f"{where}: messages have different lengths {sizes}")
    t = np.asarray(stamps, dtype=np.int64)
    check_increasing(t.astype(float) * 1e-9, where)
    return t, np.vstack(values), "/".join(sorted(sources))


def import_bag(
    path: str | os.PathLike[str],
    *,
    joints_topic: str = "/joint_states",
    joint_names: list[str] | None = None,
    object_topic: str | None = None,
    object_series: bool = False,
) -> Demonstration:
    """Read one demonstration from a ROS bag (module docstring: formats, topics, time).

    Returns
    -------
    Demonstration
        ``t`` (T,) s from the first kept joint state; ``joints`` (T, J) radians in the order of
        ``joint_names`` (also its ``joint_names``); ``object_state`` (k,) or, with
        ``object_series``, (T, k), k = 0 without an object topic; ``context_names`` as in the
        module docstring; ``meta`` names the source, topics, joints and time sources.

    Raises
    ------
    RecordingError
        Naming the bag and topic: not a bag or unreadable, empty, a missing topic or an
        unsupported type, joint names not found, unsorted stamps, bad object sizes.
    """
    check_bag_arguments(path, joints_topic, joint_names, object_topic, object_series)
    bag = Path(path)
    reader = _open(bag)
    try:
        if reader.message_count == 0:
            raise RecordingError(f"bag {str(bag)!r} is empty (no messages)")
        where = f"bag {str(bag)!r}, topic {joints_topic!r}"
        conns = _topic(reader, bag, joints_topic, (JOINT_STATE,))
        records = list(reader.messages(connections=conns))
        if not records:
            raise RecordingError(f"{where}: no messages")
        msgtype = conns[0].msgtype
        states = decode_joint_states([r[2] for r in records], lambda raw: reader.deserialize(raw, msgtype),
                                     ros1=not reader.is2)
        names, keep, q = select_joints(states, joint_names)
        check_joint_values(states.names, names, q, where)
        if q.shape[0] == 0:
            seen = sorted({n for ns in states.names for n in ns})
            missing = [n for n in names if n not in seen] or list(names)
            raise RecordingError(f"{where}: joint names not found: {', '.join(missing) or '(none)'} "
                                 f"(the topic has: {', '.join(seen) or 'no positions'})")
        stamp_ns = states.stamp_ns[keep]
        time_source = "header"
        if not np.any(stamp_ns):
            stamp_ns = np.array([records[i][1] for i in states.index[keep]], dtype=np.int64)
            time_source = "bag (header stamps are zero)"
        t_abs = (stamp_ns - stamp_ns[0]).astype(float) * 1e-9
        check_increasing(t_abs, where)
        meta: dict[str, Any] = {
            "source": str(bag), "format": "ros2" if reader.is2 else "ros1", "joints_topic": joints_topic,
            "joint_names": list(names), "time_source": time_source, "start_stamp_ns": int(stamp_ns[0]),
            "n_messages": len(records), "n_skipped": int(len(records) - q.shape[0]),
        }
        state, context_names = np.zeros(0), ()
        if object_topic is not None:
            owhere = f"bag {str(bag)!r}, topic {object_topic!r}"
            oconns = _topic(reader, bag, object_topic, (*POINT_TYPES, ARRAY_TYPE))
            t_obj_ns, values, osource = _object_series(reader, oconns, owhere)
            values = object_values(values, owhere)
            state, offset = object_at((t_obj_ns - stamp_ns[0]).astype(float) * 1e-9, values, t_abs,
                                      series=object_series)
            context_names = (POINT_FIELDS if oconns[0].msgtype in POINT_TYPES
                             else tuple(f"obj_{i}" for i in range(values.shape[1])))
            meta.update(object_topic=object_topic, object_type=oconns[0].msgtype, object_time_source=osource,
                        object_series=bool(object_series), object_offset_s=offset)
    except _reader_errors() as exc:  # a bag whose index opened but whose chunks are corrupt
        raise RecordingError(f"bag {str(bag)!r} cannot be read: {type(exc).__name__}: {exc}"[:300]) from None
    finally:
        reader.close()
    return Demonstration(t=t_abs, object_state=state, joints=q, meta=meta, context_names=context_names,
                         joint_names=tuple(names))
