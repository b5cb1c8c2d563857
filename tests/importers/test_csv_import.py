"""CSV recordings: channel selection by name and glob, object start/series, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import RecordingError
from kinesym.importers import import_csv
from kinesym.promp import load_demonstrations


def _write(path: Path, header: list[str], rows: np.ndarray, delimiter: str = ",") -> Path:
    lines = [delimiter.join(header)] + [delimiter.join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _recording(seed: int, n: int = 50) -> tuple[list[str], np.ndarray]:
    rng = np.random.default_rng(seed)
    header = ["time", "q2", "q1", "gripper", "obj_x", "obj_y", "obj_z", "q3"]
    data = rng.normal(size=(n, len(header)))
    data[:, 0] = 3.0 + np.cumsum(rng.uniform(0.001, 0.01, n))
    return header, data


@pytest.mark.parametrize("delimiter", [",", ";", "\t"])
def test_selection_by_name_and_glob_in_pattern_order(tmp_path: Path, delimiter: str) -> None:
    header, data = _recording(0)
    path = _write(tmp_path / "rec.csv", header, data, delimiter)
    demo = import_csv(path, joint_columns=["q[12]", "q3"], object_columns=["obj_*"])
    np.testing.assert_array_equal(demo.joints, data[:, [1, 2, 7]])  # glob hits in file order, then q3
    np.testing.assert_array_equal(demo.t, data[:, 0] - data[0, 0])  # auto time column 'time'
    np.testing.assert_array_equal(demo.object_state, data[0, 4:7])  # first row, no padding
    assert demo.meta["joint_names"] == ["q2", "q1", "q3"]
    assert demo.joint_names == ("q2", "q1", "q3")
    assert demo.context_names == ("obj_x", "obj_y", "obj_z")


def test_object_series_default_joints_and_time_scale(tmp_path: Path) -> None:
    header, data = _recording(1)
    header[0] = "stamp_ns"
    data[:, 0] = np.arange(data.shape[0]) * 2e6  # 2 ms in nanoseconds
    path = _write(tmp_path / "rec.csv", header, data)
    demo = import_csv(path, time_column="stamp_ns", time_scale=1e-9, object_columns=["obj_x", "obj_y", "obj_z"],
                      object_series=True)
    np.testing.assert_allclose(demo.t, np.arange(data.shape[0]) * 2e-3)
    assert demo.meta["joint_names"] == ["q2", "q1", "gripper", "q3"]  # all but time and object
    np.testing.assert_array_equal(demo.object_state, data[:, 4:7])


@pytest.mark.parametrize("n_object", [1, 4, 6])
def test_object_columns_are_context_dims_named_by_the_header(tmp_path: Path, n_object: int) -> None:
    rng = np.random.default_rng(2)
    header = ["t", *(f"c{i}" for i in range(n_object)), "q1"]
    data = rng.normal(size=(10, len(header)))
    data[:, 0] = np.arange(10) * 0.1
    demo = import_csv(_write(tmp_path / "g.csv", header, data), object_columns=["c*"], joint_columns=["q1"])
    np.testing.assert_array_equal(demo.object_state, data[0, 1:1 + n_object])
    assert demo.dim_names == (*header[1:1 + n_object], "q1")
    assert demo.as_array().shape == (10, n_object + 1)


def test_without_object_columns_there_is_no_context(tmp_path: Path) -> None:
    data = np.column_stack([np.arange(5) * 0.1, np.arange(5.0), -np.arange(5.0)])
    demo = import_csv(_write(tmp_path / "xy.csv", ["t", "x", "y"], data))
    assert demo.object_state.shape == (0,) and demo.dim_names == ("x", "y")
    np.testing.assert_array_equal(demo.as_array(), data[:, 1:])


def test_cli_writes_what_promp_fit_reads(tmp_path: Path) -> None:
    files = []
    for i in range(4):
        header, data = _recording(10 + i)
        files.append(str(_write(tmp_path / f"d{i}.csv", header, data)))
    out = tmp_path / "demos.npz"
    assert main(["demos", "import", *files, "--joint-columns", "q*", "--object-columns", "obj_*",
                 "--out", str(out)]) == 0
    demos = load_demonstrations(out)
    assert len(demos) == 4 and all(d.joints.shape == (50, 3) for d in demos)
    assert main(["promp", "fit", str(out), "--out", str(tmp_path / "m.npz")]) == 0


@pytest.mark.parametrize(("content", "kwargs", "message"), [
    ("", {}, "is empty"),
    ("t,q1\n", {}, "0 data rows"),
    ("t,q1\n0,1\n", {}, "1 data rows"),
    ("t,q1\n0,1\n1,2,3\n", {}, "line 3: 3 fields"),
    ("t,q1\n0,1\n1,abc\n", {}, "line 3, column 'q1': not a number"),
    ("t,q1\n0,1\n1,nan\n", {}, "line 3: joint values are not finite"),
    ("t,q1\n0,1\n2,2\n1,3\n", {}, "not strictly increasing at sample 2"),
    ("t,q1\n0,1\n0,2\n", {}, "not strictly increasing at sample 1"),
    ("a,q1\n0,1\n1,2\n", {}, "no time column \\(tried"),
    ("t,q1\n0,1\n1,2\n", {"time_column": "when"}, "no time column 'when'"),
    ("t,q1\n0,1\n1,2\n", {"joint_columns": ["joint*"]}, "joint column 'joint\\*' matches no column \\(columns: t, q1\\)"),
    ("t,q1,x\n0,1,nan\n1,2,0\n", {"object_columns": ["x"]}, "object values are not all finite"),
    ("t,q1,q1\n0,1,1\n1,2,2\n", {}, "repeated column names"),
    ("t,q1\n0,1\n1,2\n", {"joint_columns": ["t", "q1"]}, "selected both as joints and as time"),
])
def test_bad_csv_raises_naming_the_file(tmp_path: Path, content: str, kwargs: dict, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(RecordingError, match=f"CSV '.*bad.csv'.*{message}"):
        import_csv(path, **kwargs)


def test_cli_bad_inputs_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demos", "import", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "d.npz")]) == 2
    assert "no such file" in capsys.readouterr().err
    (tmp_path / "x.txt").write_text("t\n")
    assert main(["demos", "import", str(tmp_path / "x.txt"), "--out", str(tmp_path / "d.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a .csv file or a ROS bag" in err
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("t,q1,q2\n0,1,2\n1,2,3\n")
    b.write_text("t,q1,q3\n0,1,2\n1,2,3\n")
    assert main(["demos", "import", str(a), str(b), "--out", str(tmp_path / "d.npz")]) == 2
    assert "has channels ['q1', 'q3']" in capsys.readouterr().err
