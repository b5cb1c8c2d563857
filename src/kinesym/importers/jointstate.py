"""Fast decoding of many ``sensor_msgs/msg/JointState`` messages at once.

A joint-state stream repeats the same frame id and joint names in every message, so all
messages of one byte length usually share one layout: only the stamp and the numbers differ.
For each group of equal-length messages the first is parsed by hand (the ROS 1 wire format:
little-endian, unaligned; CDR: 4-byte encapsulation header, fields aligned to their size
relative to the payload start — OMG CDR 1.0, as ``rosbags`` writes it) and checked against
``rosbags``' own deserializer; the group is then decoded as one ``(n, length)`` byte array
with numpy. Messages whose static bytes (frame id, names, array lengths) differ from their
group's first are deserialized one by one, so the result is always the deserializer's.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointStates:
    """Decoded messages (only those carrying positions), in input order.

    Attributes
    ----------
    stamp_ns : ndarray, shape (n,) int64
        Header stamps, nanoseconds.
    names : list of tuple[str, ...]
        Joint names per message.
    positions : list of ndarray
        Positions per message (radians), same lengths as ``names``.
    index : ndarray, shape (n,) int64
        Position of each message in the input list.
    n_fast : int
        How many were decoded by the vectorized path.
    """

    stamp_ns: np.ndarray
    names: list[tuple[str, ...]]
    positions: list[np.ndarray]
    index: np.ndarray
    n_fast: int


@dataclass(frozen=True)
class _Layout:
    stamp_off: int      # sec (4 bytes) then nanosec (4 bytes)
    static_lo: int      # frame id .. position count: identical across the group
    pos_off: int        # first position double
    names: tuple[str, ...]
    n_pos: int


def _u32(raw: bytes, off: int) -> int:
    return struct.unpack_from("<I", raw, off)[0]


def _layout(raw: bytes, ros1: bool) -> _Layout | None:
    """Byte layout of one JointState message, or None if it is not parseable by hand."""
    try:
        if ros1:
            base, off = 0, 12  # seq, stamp.sec, stamp.nsec
        else:
            if raw[:2] != b"\x00\x01":  # CDR little-endian encapsulation only
                return None
            base, off = 4, 8  # payload: stamp.sec, stamp.nanosec
        align = (lambda o, n: o) if ros1 else (lambda o, n: o + (-o) % n)
        off = off + 4 + _u32(raw, base + off)  # frame_id: length (incl. NUL for CDR) + bytes
        off = align(off, 4)
        n_names = _u32(raw, base + off)
        off += 4
        names = []
        for _ in range(n_names):
            off = align(off, 4)
            length = _u32(raw, base + off)
            text = raw[base + off + 4: base + off + 4 + length]
            names.append(text.rstrip(b"\0").decode("utf-8"))
            off += 4 + length
        off = align(off, 4)
        n_pos = _u32(raw, base + off)
        off += 4
        if n_pos:
            off = align(off, 8)
        if base + off + 8 * n_pos > len(raw):
            return None
        return _Layout(base + (4 if ros1 else 0), base + (12 if ros1 else 8), base + off, tuple(names), n_pos)
    except (struct.error, UnicodeDecodeError):
        return None


def decode_joint_states(raws: Sequence[bytes], deserialize: Callable[[bytes], object], *, ros1: bool) -> JointStates:
    """Decode ``raws`` (serialized JointState messages) into stamps, names and positions.

    Parameters
    ----------
    raws : sequence of bytes
        Messages as stored in the bag.
    deserialize : callable
        ``rosbags``' deserializer for one message (the reference and the fallback).
    ros1 : bool
        ROS 1 wire format, else CDR.
    """
    lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=len(raws))
    stamps = np.zeros(len(raws), dtype=np.int64)
    names: list[tuple[str, ...] | None] = [None] * len(raws)
    positions: list[np.ndarray | None] = [None] * len(raws)
    slow: list[int] = []
    n_fast = 0
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        first = raws[rows[0]]
        lay = _layout(first, ros1)
        ref = deserialize(first)
        if (lay is None or lay.n_pos == 0 or tuple(ref.name) != lay.names
                or not np.array_equal(np.frombuffer(first, "<f8", lay.n_pos, lay.pos_off), ref.position)):
            slow.extend(rows.tolist())
            continue
        buf = np.frombuffer(b"".join(raws[i] for i in rows), dtype=np.uint8).reshape(rows.size, int(length))
        static = buf[:, lay.static_lo: lay.pos_off]
        same = np.all(static == static[0], axis=1)
        slow.extend(rows[~same].tolist())
        good, block = rows[same], buf[same]
        sec_type = "<u4" if ros1 else "<i4"  # ROS 1 time is unsigned, builtin_interfaces/Time.sec signed
        sec = np.ascontiguousarray(block[:, lay.stamp_off: lay.stamp_off + 4]).view(sec_type)[:, 0].astype(np.int64)
        nsec = np.ascontiguousarray(block[:, lay.stamp_off + 4: lay.stamp_off + 8]).view("<u4")[:, 0]
        stamps[good] = sec * 1_000_000_000 + nsec
        pos = np.ascontiguousarray(block[:, lay.pos_off: lay.pos_off + 8 * lay.n_pos]).view("<f8")
        for k, i in enumerate(good):
            names[i] = lay.names
            positions[i] = pos[k]
        n_fast += good.size
    for i in slow:
        msg = deserialize(raws[i])
        stamps[i] = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        names[i] = tuple(msg.name)
        positions[i] = np.asarray(msg.position, dtype=float)
    keep = [i for i in range(len(raws)) if positions[i] is not None and positions[i].size > 0]
    return JointStates(
        stamp_ns=stamps[keep],
        names=[names[i] for i in keep],  # type: ignore[misc]
        positions=[positions[i] for i in keep],  # type: ignore[misc]
        index=np.asarray(keep, dtype=np.int64),
        n_fast=n_fast,
    )


def select_joints(states: JointStates, wanted: Sequence[str] | None) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Messages holding every wanted joint, as (names, keep mask (n,), positions (n_kept, J)).

    ``wanted`` None means the joints of the first message. Messages without all of them
    (e.g. a gripper's own JointState on the same topic) are not kept.
    """
    if wanted is None:
        wanted = states.names[0] if states.names else ()
    wanted = tuple(wanted)
    keep = np.zeros(len(states.names), dtype=bool)
    rows: list[np.ndarray] = []
    cache: dict[tuple[str, ...], np.ndarray | None] = {}
    for i, (msg_names, pos) in enumerate(zip(states.names, states.positions, strict=True)):
        if msg_names not in cache:
            lookup = {n: k for k, n in enumerate(msg_names)}
            cache[msg_names] = np.array([lookup[n] for n in wanted]) if all(n in lookup for n in wanted) else None
        order = cache[msg_names]
        if order is not None and len(pos) == len(msg_names):
            keep[i] = True
            rows.append(pos[order])
    q = np.vstack(rows) if rows else np.zeros((0, len(wanted)))
    return wanted, keep, q
