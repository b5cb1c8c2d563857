"""Bags written by rosbags' own writers (ROS 1, ROS 2 sqlite3, ROS 2 MCAP) import to the written values."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.importers import BAG_FORMATS, import_bag, write_demo_bag
from kinesym.promp import load_demonstrations

NAMES = [f"panda_joint{i}" for i in range(1, 8)]


def _bag_path(tmp: Path, fmt: str, name: str = "demo") -> Path:
    return tmp / (f"{name}.bag" if fmt == "ros1" else name)


def _recording(seed: int, n: int = 150, rate_hz: float = 500.0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz + rng.uniform(0, 1e-4, n)  # jittered, still increasing
    q = rng.uniform(-2.5, 2.5, (n, len(NAMES)))
    return t, q


@pytest.mark.parametrize("fmt", BAG_FORMATS)
@pytest.mark.parametrize(("object_type", "k"), [("geometry_msgs/msg/PointStamped", 3),
                                                ("geometry_msgs/msg/PoseStamped", 3),
                                                ("std_msgs/msg/Float64MultiArray", 9),
                                                ("std_msgs/msg/Float64MultiArray", 4)])
def test_joints_and_object_round_trip(tmp_path: Path, fmt: str, object_type: str, k: int) -> None:
    t, q = _recording(seed=k + len(fmt))
    t_obj = np.array([-0.05, 0.1, 0.2])  # one sample before the start, two during
    obj = np.random.default_rng(1).uniform(-1, 1, (3, k))
    bag = write_demo_bag(_bag_path(tmp_path, fmt), t, NAMES, q, fmt=fmt, object_type=object_type,
                         object_t_s=t_obj, object_values=obj)
    wanted = ["panda_joint3", "panda_joint1", "panda_joint7"]
    demo = import_bag(bag, joint_names=wanted, object_topic="/object")
    np.testing.assert_array_equal(demo.joints, q[:, [2, 0, 6]])
    np.testing.assert_allclose(demo.t, t - t[0], atol=2e-9)  # nanosecond stamps
    np.testing.assert_array_equal(demo.object_state, obj[0])  # the latest sample at or before the start
    point = object_type != "std_msgs/msg/Float64MultiArray"
    assert demo.context_names == (("x", "y", "z") if point else tuple(f"obj_{i}" for i in range(k)))
    assert demo.meta["joint_names"] == wanted and demo.joint_names == tuple(wanted)
    assert demo.meta["object_type"] == object_type
    assert demo.meta["object_offset_s"] == pytest.approx(t_obj[0] - t[0], abs=2e-9)


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_object_series_is_interpolated_at_joint_stamps(tmp_path: Path, fmt: str) -> None:
    t, q = _recording(seed=3)
    t_obj = np.linspace(0.0, t[-1] + 0.01, 7)
    obj = np.column_stack([np.sin(t_obj), np.cos(t_obj), t_obj])
    bag = write_demo_bag(_bag_path(tmp_path, fmt), t, NAMES, q, fmt=fmt,
                         object_type="geometry_msgs/msg/PointStamped", object_t_s=t_obj, object_values=obj)
    demo = import_bag(bag, object_topic="/object", object_series=True)
    assert demo.object_state.shape == (t.size, 3)
    for j in range(3):
        np.testing.assert_allclose(demo.object_state[:, j], np.interp(t, t_obj, obj[:, j]), atol=1e-8)
    np.testing.assert_array_equal(demo.joints, q)  # default joints: the first message's, in its order
    assert demo.meta["joint_names"] == NAMES


@pytest.mark.parametrize("fmt", ["sqlite3", "mcap"])
def test_bare_ros2_storage_file(tmp_path: Path, fmt: str) -> None:
    t, q = _recording(seed=4, n=40)
    bag = write_demo_bag(tmp_path / "bag", t, NAMES, q, fmt=fmt)
    storage = next(bag.glob("*.db3" if fmt == "sqlite3" else "*.mcap"))
    np.testing.assert_array_equal(import_bag(storage).joints, q)


def _mixed_bag(tmp: Path, fmt: str, t: np.ndarray, q: np.ndarray) -> Path:
    """JointState stream with a gripper's own messages and a changing frame id interleaved."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)
    serialize = ts.serialize_ros1 if fmt == "ros1" else ts.serialize_cdr
    state = "sensor_msgs/msg/JointState"

    def msg(stamp: int, names: list[str], pos: np.ndarray, frame: str):
        sec, nsec = divmod(stamp, 10**9)
        time = ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
        head = (ts.types["std_msgs/msg/Header"](seq=0, stamp=time, frame_id=frame) if fmt == "ros1"
                else ts.types["std_msgs/msg/Header"](stamp=time, frame_id=frame))
        empty = np.zeros(0)
        return serialize(ts.types[state](header=head, name=names, position=pos, velocity=empty, effort=empty), state)

    if fmt == "ros1":
        from rosbags.rosbag1 import Writer
        writer, path = Writer(tmp / "mixed.bag"), tmp / "mixed.bag"
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
        writer, path = Writer(tmp / "mixed", version=9, storage_plugin=plugin), tmp / "mixed"
    with writer:
        conn = writer.add_connection("/joint_states", state, typestore=ts)
        for i, ti in enumerate(t):
            stamp = 10**18 + int(round(ti * 1e9))
            # another length: another layout group; same length, other bytes ("tool"): decoded one by one
            frame = ("base", "tool", "base_link_long_name")[i % 3]
            writer.write(conn, stamp, bytes(msg(stamp, NAMES, q[i], frame)))
            writer.write(conn, stamp + 1, bytes(msg(stamp + 1, ["finger1", "finger2"], np.array([0.01, 0.02]), "")))
    return path


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_interleaved_gripper_messages_are_skipped(tmp_path: Path, fmt: str) -> None:
    t, q = _recording(seed=5, n=60)
    bag = _mixed_bag(tmp_path, fmt, t, q)
    demo = import_bag(bag)
    np.testing.assert_array_equal(demo.joints, q)
    assert demo.meta["n_skipped"] == t.size
    only_fingers = import_bag(bag, joint_names=["finger2", "finger1"])
    np.testing.assert_array_equal(only_fingers.joints, np.tile([0.02, 0.01], (t.size, 1)))


def test_cli_import_then_promp_fit(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bags = []
    for i, fmt in enumerate(BAG_FORMATS):
        t, q = _recording(seed=10 + i, n=80)
        bags.append(write_demo_bag(_bag_path(tmp_path, fmt, f"d{i}"), t, NAMES, q, fmt=fmt,
                                   object_type="geometry_msgs/msg/PointStamped", object_t_s=np.zeros(1),
                                   object_values=np.array([[0.6, -0.1, 0.02 * i]])))
    out = tmp_path / "demos.npz"
    code = main(["demos", "import", *map(str, bags), "--object-topic", "/object",
                 "--joint-names", "panda_joint1,panda_joint2", "panda_joint3", "--out", str(out)])
    assert code == 0
    demos = load_demonstrations(out)
    assert [d.joints.shape for d in demos] == [(80, 3)] * 3
    assert [d.object_state[2] for d in demos] == pytest.approx([0.0, 0.02, 0.04])
    assert main(["promp", "fit", str(out), "--out", str(tmp_path / "model.npz")]) == 0


def test_point_topic_gives_three_context_dims_before_seven_joints(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    bags = []
    for i in range(3):
        t, q = _recording(seed=20 + i, n=60)
        bags.append(write_demo_bag(_bag_path(tmp_path, "mcap", f"p{i}"), t, NAMES, q, fmt="mcap",
                                   object_type="geometry_msgs/msg/PointStamped", object_t_s=np.zeros(1),
                                   object_values=np.array([[0.5 + 0.05 * i, -0.1, 0.02]])))
    out, model = tmp_path / "demos.npz", tmp_path / "model.npz"
    assert main(["demos", "import", *map(str, bags), "--object-topic", "/object", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["promp", "fit", str(out), "--out", str(model)]) == 0
    fitted = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert fitted["n_dims"] == 10
    assert fitted["dim_names"] == ["x", "y", "z", *NAMES]
