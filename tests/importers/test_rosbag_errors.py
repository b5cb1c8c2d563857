"""Bad bags raise RecordingError naming the bag and topic; the CLI exits 2 with one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import RecordingError
from kinesym.importers import BAG_FORMATS, import_bag, write_demo_bag

NAMES = ["j1", "j2", "j3"]


def _bag(tmp: Path, fmt: str, **kwargs) -> Path:
    t = np.arange(20) / 100.0
    q = np.outer(t, [1.0, 2.0, 3.0])
    return write_demo_bag(tmp / ("b.bag" if fmt == "ros1" else "b"), t, NAMES, q, fmt=fmt, **kwargs)


def _raw_bag(tmp: Path, fmt: str, topic: str, msgtype: str, messages: list[tuple[int, object]]) -> Path:
    """A bag with one connection and the given (bag time ns, message) pairs, written as given."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)
    if fmt == "ros1":
        from rosbags.rosbag1 import Writer
        path = tmp / "raw.bag"
        writer = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        path = tmp / "raw"
        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3)
    with writer:
        conn = writer.add_connection(topic, msgtype, typestore=ts)
        for stamp, build in messages:
            msg = build(ts)
            writer.write(conn, stamp, bytes((ts.serialize_ros1 if fmt == "ros1" else ts.serialize_cdr)(msg, msgtype)))
    return path


def _joint_state(sec: int, ros1: bool):
    def build(ts):
        time = ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=0)
        head = (ts.types["std_msgs/msg/Header"](seq=0, stamp=time, frame_id="") if ros1
                else ts.types["std_msgs/msg/Header"](stamp=time, frame_id=""))
        return ts.types["sensor_msgs/msg/JointState"](header=head, name=NAMES, position=np.ones(3),
                                                      velocity=np.zeros(0), effort=np.zeros(0))
    return build


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_missing_topic_names_bag_and_topic(tmp_path: Path, fmt: str) -> None:
    bag = _bag(tmp_path, fmt)
    with pytest.raises(RecordingError, match=r"bag '.*b(\.bag)?': no topic '/arm/joint_states'.*/joint_states"):
        import_bag(bag, joints_topic="/arm/joint_states")
    with pytest.raises(RecordingError, match=r"no topic '/object'"):
        import_bag(bag, object_topic="/object")


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_joint_names_not_found(tmp_path: Path, fmt: str) -> None:
    with pytest.raises(RecordingError, match=r"topic '/joint_states': joint names not found: j9 .*j1, j2, j3"):
        import_bag(_bag(tmp_path, fmt), joint_names=["j1", "j9"])


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_empty_bag(tmp_path: Path, fmt: str) -> None:
    bag = _raw_bag(tmp_path, fmt, "/joint_states", "sensor_msgs/msg/JointState", [])
    with pytest.raises(RecordingError, match=r"bag '.*raw(\.bag)?' is empty"):
        import_bag(bag)


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_unsorted_header_stamps(tmp_path: Path, fmt: str) -> None:
    ros1 = fmt == "ros1"
    messages = [(10**9 * (i + 1), _joint_state(sec, ros1)) for i, sec in enumerate([5, 6, 8, 7, 9])]
    bag = _raw_bag(tmp_path, fmt, "/joint_states", "sensor_msgs/msg/JointState", messages)
    with pytest.raises(RecordingError, match=r"topic '/joint_states': time stamps are not strictly increasing at sample 3"):
        import_bag(bag)


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_wrong_message_types_and_sizes(tmp_path: Path, fmt: str) -> None:
    bag = _bag(tmp_path, fmt, object_type="std_msgs/msg/Float64MultiArray", object_t_s=np.zeros(1),
               object_values=np.ones((1, 0)))
    with pytest.raises(RecordingError, match=r"topic '/object'.*no numbers"):
        import_bag(bag, object_topic="/object")
    with pytest.raises(RecordingError, match=r"topic '/object': type std_msgs/msg/Float64MultiArray is not supported"):
        import_bag(bag, joints_topic="/object")


def test_not_a_bag_and_corrupt_files(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="no such file"):
        import_bag(tmp_path / "missing.bag")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(RecordingError, match="not a ROS bag"):
        import_bag(tmp_path / "notes.txt")
    for name in ("junk.bag", "junk.mcap", "junk.db3"):
        (tmp_path / name).write_bytes(b"\x00garbage" * 50)
        with pytest.raises(RecordingError, match="cannot be read"):
            import_bag(tmp_path / name)


def test_cli_exit_2_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = _bag(tmp_path, "mcap")
    code = main(["demos", "import", str(bag), "--joint-names", "nope", "--out", str(tmp_path / "d.npz")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "joint names not found: nope" in err
    assert not (tmp_path / "d.npz").exists()
