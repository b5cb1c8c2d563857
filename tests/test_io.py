"""Model files: round trips, and every kind of bad file becomes a ModelFileError."""

from __future__ import annotations

import json
import pickle
import zipfile

import numpy as np
import pytest

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import atomic_write_text, load_json, load_npz, save_json, save_npz


def test_npz_round_trip_keeps_arrays_and_meta(tmp_path):
    path = tmp_path / "m.npz"
    arrays = {"a": np.arange(6.0).reshape(2, 3), "b": np.array([1, 2], dtype=np.int32)}
    save_npz(path, "thing", arrays, {"n": 3, "names": ["x", "y"]})
    loaded, meta = load_npz(path, "thing")
    np.testing.assert_array_equal(loaded["a"], arrays["a"])
    assert loaded["b"].dtype == np.int32
    assert meta == {"n": 3, "names": ["x", "y"]}


def test_missing_file_is_a_model_file_error(tmp_path):
    with pytest.raises(ModelFileError, match="no such file"):
        load_npz(tmp_path / "nope.npz", "thing")


def test_truncated_file_is_a_model_file_error(tmp_path):
    path = tmp_path / "m.npz"
    save_npz(path, "thing", {"a": np.ones(1000)})
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError):
        load_npz(path, "thing")


def test_foreign_npz_is_rejected(tmp_path):
    path = tmp_path / "foreign.npz"
    np.savez(path, a=np.ones(3))
    with pytest.raises(ModelFileError, match="not a kinesym file"):
        load_npz(path, "thing")


def test_pickled_npz_is_rejected(tmp_path):
    path = tmp_path / "pickled.npz"
    np.savez(path, __kinesym__=np.array([{"x": 1}], dtype=object))
    with pytest.raises(ModelFileError, match="pickle"):
        load_npz(path, "thing")


def test_plain_pickle_file_is_rejected(tmp_path):
    path = tmp_path / "model.npz"
    path.write_bytes(pickle.dumps({"weights": [1, 2, 3]}))
    with pytest.raises(ModelFileError):
        load_npz(path, "thing")


def test_wrong_kind_and_version_are_rejected(tmp_path):
    path = tmp_path / "m.npz"
    save_npz(path, "thing", {"a": np.ones(2)}, version=7)
    with pytest.raises(ModelFileError, match="expected a 'other'"):
        load_npz(path, "other")
    with pytest.raises(ModelFileError, match="version 7"):
        load_npz(path, "thing")


def test_object_arrays_are_never_written(tmp_path):
    with pytest.raises(ValueError, match="object"):
        save_npz(tmp_path / "m.npz", "thing", {"a": np.array([{}], dtype=object)})


def test_json_round_trip_and_checks(tmp_path):
    path = tmp_path / "r.json"
    save_json(path, "report", {"x": np.float64(1.5), "v": np.arange(3)})
    assert load_json(path, "report") == {"x": 1.5, "v": [0, 1, 2]}
    with pytest.raises(ModelFileError):
        load_json(path, "model")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ModelFileError, match="not JSON"):
        load_json(tmp_path / "bad.json", "report")
    (tmp_path / "foreign.json").write_text(json.dumps({"a": 1}))
    with pytest.raises(ModelFileError, match="not a kinesym file"):
        load_json(tmp_path / "foreign.json", "report")


def test_atomic_write_leaves_no_temporary_files(tmp_path):
    atomic_write_text(tmp_path / "out.txt", "hello")
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_zip_without_npy_members_is_rejected(tmp_path):
    path = tmp_path / "z.npz"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("readme.txt", "hello")
    with pytest.raises(KinesymError):
        load_npz(path, "thing")
