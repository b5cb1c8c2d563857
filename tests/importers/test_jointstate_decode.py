"""The vectorized JointState decoder agrees with rosbags' deserializer message by message."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.importers.jointstate import decode_joint_states, select_joints


@pytest.mark.parametrize("ros1", [True, False])
def test_vectorized_decode_matches_the_deserializer(ros1: bool) -> None:
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    kind = "sensor_msgs/msg/JointState"
    rng = np.random.default_rng(0)
    raws = []
    for i in range(200):
        names = ["a", "bb", "ccc"] if i % 7 else ["bb", "a", "ccc"]  # same length, other bytes
        frame = "x" * (i % 4)  # four layout groups (CDR pads strings to 4 bytes)
        time = ts.types["builtin_interfaces/msg/Time"](sec=100 + i, nanosec=int(rng.integers(0, 10**9)))
        head = (ts.types["std_msgs/msg/Header"](seq=i, stamp=time, frame_id=frame) if ros1
                else ts.types["std_msgs/msg/Header"](stamp=time, frame_id=frame))
        n_vel = i % 2 * 3
        msg = ts.types[kind](header=head, name=names, position=rng.normal(size=3), velocity=rng.normal(size=n_vel),
                             effort=np.zeros(0))
        raws.append(bytes((ts.serialize_ros1 if ros1 else ts.serialize_cdr)(msg, kind)))
    deser = (lambda raw: ts.deserialize_ros1(raw, kind)) if ros1 else (lambda raw: ts.deserialize_cdr(raw, kind))
    states = decode_joint_states(raws, deser, ros1=ros1)
    assert 0 < states.n_fast < len(raws)  # both paths ran
    for k, raw in enumerate(raws):
        ref = deser(raw)
        assert states.stamp_ns[k] == ref.header.stamp.sec * 10**9 + ref.header.stamp.nanosec
        assert states.names[k] == tuple(ref.name)
        np.testing.assert_array_equal(states.positions[k], ref.position)
    names, keep, q = select_joints(states, ["ccc", "a"])
    assert names == ("ccc", "a") and keep.all()
    for k, raw in enumerate(raws):
        ref = deser(raw)
        np.testing.assert_array_equal(q[k], [ref.position[list(ref.name).index(n)] for n in ("ccc", "a")])
