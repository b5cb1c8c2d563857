"""Demonstrations of any shape: k >= 0 context dims and n >= 1 trajectory dims with channel names."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import DemonstrationError, ModelFileError
from kinesym.io import save_npz
from kinesym.promp import ProMP, load_demonstrations, save_demonstrations
from kinesym.types import GRASP_STATE_NAMES, Demonstration


def _demo(seed: int, k: int, n: int, **names) -> Demonstration:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 20)
    return Demonstration(t=t, object_state=rng.normal(size=k), joints=rng.normal(size=(20, n)), **names)


def test_names_default_and_flow_into_the_model() -> None:
    assert _demo(0, 9, 7).dim_names == (*GRASP_STATE_NAMES, *(f"q{j}" for j in range(1, 8)))
    assert _demo(0, 2, 1).dim_names == ("obj_0", "obj_1", "q1")
    demos = [_demo(i, 0, 2, joint_names=("x", "y")) for i in range(4)]
    assert demos[0].as_array().shape == (20, 2)  # no phantom context dims
    model = ProMP(4).fit(demos)
    assert model.dim_names_ == ("x", "y")
    np.testing.assert_array_equal(model.dim_index(["y", "x"]), [1, 0])


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"joint_names": ("a", "b")}, "joint_names has 2 names for 3 dims"),
    ({"context_names": ("a",), "joint_names": ("a", "b", "c")}, "repeated: a"),
    ({"context_names": ("a", "")}, "non-empty strings"),
])
def test_bad_channel_names_raise(kwargs: dict, message: str) -> None:
    with pytest.raises(DemonstrationError, match=message):
        _demo(0, 1 if "context_names" in kwargs and len(kwargs["context_names"]) == 1 else 2, 3, **kwargs)


def test_demonstrations_without_trajectory_dims_or_with_mixed_names_are_refused(tmp_path: Path) -> None:
    with pytest.raises(DemonstrationError, match="at least one trajectory dim"):
        Demonstration(t=np.arange(3.0), object_state=np.zeros(2), joints=np.zeros((3, 0)))
    a, b = _demo(0, 1, 2), _demo(1, 1, 2, joint_names=("u", "v"))
    with pytest.raises(DemonstrationError, match="demo 1 has channels"):
        save_demonstrations(tmp_path / "d.npz", [a, b])
    with pytest.raises(DemonstrationError, match="demo 1 has channels"):
        ProMP(3).fit([a, b])


@pytest.mark.parametrize("k", [0, 3, 9])
def test_file_round_trip_keeps_context_size_and_names(tmp_path: Path, k: int) -> None:
    names = {"context_names": tuple(f"c{i}" for i in range(k)), "joint_names": ("j1", "j2")}
    demos = [_demo(i, k, 2, **names) for i in range(3)]
    back = load_demonstrations(save_demonstrations(tmp_path / "d.npz", demos))
    for d, b in zip(demos, back, strict=True):
        assert b.context_names == d.context_names and b.joint_names == d.joint_names
        np.testing.assert_array_equal(b.object_state, d.object_state)
        np.testing.assert_array_equal(b.joints, d.joints)


def _legacy_demos_file(path: Path, n_joints: int) -> Path:
    """The layout every earlier writer used: a (T, 9) object state, no context names."""
    t = np.tile(np.linspace(0.0, 1.0, 10), 2)
    rng = np.random.default_rng(5)
    n_dims = 9 + n_joints
    names = [*GRASP_STATE_NAMES, *(f"q{j}" for j in range(1, 8))] if n_dims == 16 else [f"y{d}" for d in range(n_dims)]
    arrays = {"t": t, "joints": rng.normal(size=(20, n_joints)),
              "object_state": np.repeat(rng.normal(size=(2, 9)), 10, axis=0),
              "object_constant": np.array([True, True]), "offsets": np.array([0, 10, 20], dtype=np.int64)}
    meta = {"n_demos": 2, "dim_names": names, "extra_keys": [], "demo_meta": [{}, {}]}
    return save_npz(path, "demonstrations", arrays, meta, version=1)


@pytest.mark.parametrize("n_joints", [7, 2])
def test_legacy_demonstrations_files_still_load(tmp_path: Path, n_joints: int) -> None:
    demos = load_demonstrations(_legacy_demos_file(tmp_path / "old.npz", n_joints))
    assert [d.object_state.shape for d in demos] == [(9,), (9,)]
    assert demos[0].joints.shape == (10, n_joints)
    expected = "obj_c_x" if n_joints == 7 else "y0"
    assert demos[0].context_names[0] == expected and len(demos[0].dim_names) == 9 + n_joints
    assert ProMP(3).fit(demos).n_dims_ == 9 + n_joints


def test_a_file_whose_names_disagree_with_its_arrays_is_refused(tmp_path: Path) -> None:
    demos = [_demo(i, 2, 2) for i in range(2)]
    path = save_demonstrations(tmp_path / "d.npz", demos)
    from kinesym.io import load_npz

    arrays, meta = load_npz(path, "demonstrations", versions=(1,))
    meta["context_names"] = ["only_one"]
    save_npz(tmp_path / "bad.npz", "demonstrations", arrays, meta, version=1)
    with pytest.raises(ModelFileError, match="context"):
        load_demonstrations(tmp_path / "bad.npz")


def test_csv_t_x_y_through_import_fit_and_condition(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    files = []
    for i in range(4):
        t = np.linspace(0.0, 1.0 + 0.1 * i, 25)
        rows = np.column_stack([t, np.sin(3 * t) + 0.1 * i, np.cos(2 * t) - 0.05 * i])
        path = tmp_path / f"d{i}.csv"
        np.savetxt(path, rows, delimiter=",", header="t,x,y", comments="")
        files.append(str(path))
    demos, model, traj = tmp_path / "demos.npz", tmp_path / "m.npz", tmp_path / "traj.csv"
    assert main(["demos", "import", *files, "--out", str(demos)]) == 0
    assert main(["promp", "fit", str(demos), "--out", str(model)]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["dim_names"] == ["x", "y"]
    assert main(["promp", "condition", str(model), "--dims", "x", "y", "--values", "0.0", "0.0",
                 "--out", str(traj)]) == 0
    header = traj.read_text().splitlines()[0].split(",")
    assert header == ["phase", "time_s", "x_mean", "y_mean", "x_std", "y_std"]
    first = np.loadtxt(traj, delimiter=",", skiprows=1)[0]
    assert abs(first[2]) < 0.01 and abs(first[3]) < 0.01  # conditioned on x = y = 0 at phase 0
