"""Benchmark of ``kinesym demos import`` on ROS bags: a 60 s, 500 Hz joint-state recording.

For each bag format (ROS 1 ``.bag``, ROS 2 sqlite3, ROS 2 MCAP) one bag of 30 000
``sensor_msgs/msg/JointState`` messages (7 joints) plus a ``PointStamped`` object is written
with rosbags' own writers; then, in the same run and on the same bag, the best of
``--repeats`` wall-clock times of

* kinesym: :func:`kinesym.importers.import_bag` (vectorized decoding, checks, alignment),
* the peer: the plain rosbags loop — ``AnyReader``, ``deserialize`` every message, stack
  the stamps and positions (no checks, no joint selection, no object).

Prints one JSON line: seconds per format, messages, kinesym/peer ratios, and whether the
imported values equal the written ones. Usage: ``python benchmarks/import_bench.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from kinesym.importers import BAG_FORMATS, import_bag, write_demo_bag

DURATION_S, RATE_HZ = 60.0, 500.0
NAMES = [f"panda_joint{i}" for i in range(1, 8)]


def rosbags_loop(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The peer: deserialize every JointState with rosbags; (stamps ns (T,), positions (T, J))."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    stamps, rows = [], []
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        conns = [c for c in reader.connections if c.topic == "/joint_states"]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            rows.append(msg.position)
    return np.asarray(stamps), np.vstack(rows)


def best_of(fn, repeats: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    n = int(DURATION_S * RATE_HZ)
    t = np.arange(n) / RATE_HZ
    q = np.sin(np.outer(t, np.linspace(0.2, 1.4, len(NAMES))))
    out: dict[str, object] = {"bench": "import", "duration_s": DURATION_S, "rate_hz": RATE_HZ, "n_messages": n,
                              "peer": "rosbags AnyReader + deserialize per message", "limit_s": 2.0}
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in BAG_FORMATS:
            bag = write_demo_bag(Path(tmp) / (f"{fmt}.bag" if fmt == "ros1" else fmt), t, NAMES, q, fmt=fmt,
                                 object_type="geometry_msgs/msg/PointStamped", object_t_s=np.zeros(1),
                                 object_values=np.array([[0.6, -0.1, 0.05]]))
            ours, demo = best_of(lambda b=bag: import_bag(b, object_topic="/object"), args.repeats)
            peer, (_, positions) = best_of(lambda b=bag: rosbags_loop(b), args.repeats)
            out[fmt] = {"kinesym_s": round(ours, 3), "peer_s": round(peer, 3), "ratio": round(ours / peer, 3),
                        "values_equal": bool(np.array_equal(demo.joints, q) and np.array_equal(positions, q)),
                        "within_limit": ours <= 2.0}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
