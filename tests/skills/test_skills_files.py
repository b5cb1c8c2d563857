"""Skill library files: round trip, and every kind of bad file is a ModelFileError."""

from __future__ import annotations

import json
import pickle
import types

import numpy as np
import pytest

from kinesym.errors import KinesymError, ModelFileError
from kinesym.sim.collab_scene import Layout
from kinesym.skills import SkillLibrary


@pytest.fixture
def saved(library, tmp_path_factory):
    path = tmp_path_factory.mktemp("lib") / "skills"
    library.save(path)
    return path


def test_round_trip_gives_the_same_trajectories(scene, library, saved):
    loaded = SkillLibrary.load(saved)
    assert loaded.names == library.names
    files = {p.name for p in saved.iterdir()}
    assert {"skills.json", *(f"{n}.npz" for n in library.names)} <= files
    assert not any(f.endswith(".pkl") or f.endswith(".pickle") for f in files)
    for name in library.names:
        a, b = library[name], loaded[name]
        assert a.context_names == b.context_names and a.context_dims == b.context_dims
        c = a.model.weight_mean.size
        assert np.array_equal(a.model.weight_mean, b.model.weight_mean) and c > 0
        assert np.array_equal(a.model.weight_cov, b.model.weight_cov)
    skill = library["pick"]
    scene.reset(Layout.random(3, n_far=0))
    target = skill.perceive(scene, color=scene.layout.objects[1].color)
    for x, y in zip(library["pick"].plan(target), loaded["pick"].plan(target), strict=True):
        assert np.allclose(x, y)


def _copy(src, dst):
    dst.mkdir()
    for f in src.iterdir():
        (dst / f.name).write_bytes(f.read_bytes())
    return dst


def test_missing_directory_and_index(tmp_path):
    with pytest.raises(ModelFileError):
        SkillLibrary.load(tmp_path / "nothing")
    with pytest.raises(ModelFileError):
        SkillLibrary.load(tmp_path)


def test_truncated_model(saved, tmp_path):
    d = _copy(saved, tmp_path / "t")
    data = (d / "pick.npz").read_bytes()
    (d / "pick.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError):
        SkillLibrary.load(d)


def test_pickled_model_is_refused(saved, tmp_path):
    d = _copy(saved, tmp_path / "p")
    (d / "place.npz").write_bytes(pickle.dumps({"weight_mean": [1.0]}))
    with pytest.raises(ModelFileError):
        SkillLibrary.load(d)


def test_missing_model_file(saved, tmp_path):
    d = _copy(saved, tmp_path / "m")
    (d / "give.npz").unlink()
    with pytest.raises(ModelFileError):
        SkillLibrary.load(d)


@pytest.mark.parametrize("edit", ["kind", "version", "unknown_skill", "context", "not_json"])
def test_bad_index(saved, tmp_path, edit):
    d = _copy(saved, tmp_path / edit)
    doc = json.loads((d / "skills.json").read_text())
    if edit == "kind":
        doc["kind"] = "promp"
    elif edit == "version":
        doc["version"] = 99
    elif edit == "unknown_skill":
        doc["skills"][0]["name"] = "juggle"
    elif edit == "context":
        doc["skills"][0]["context_names"] = ["x"]
    text = "{not json" if edit == "not_json" else json.dumps(doc)
    (d / "skills.json").write_text(text)
    with pytest.raises(ModelFileError):
        SkillLibrary.load(d)


def test_model_of_the_wrong_skill(saved, tmp_path):
    d = _copy(saved, tmp_path / "w")
    (d / "pick.npz").write_bytes((d / "place.npz").read_bytes())  # place has other context dims
    with pytest.raises(ModelFileError):
        SkillLibrary.load(d)


def test_failed_save_leaves_the_old_library(library, saved, tmp_path):
    d = _copy(saved, tmp_path / "keep")
    before = (d / "skills.json").read_bytes()
    class FullDisk:
        def save(self, path):
            raise OSError("no space left on device")

    broken = types.SimpleNamespace(name="place", context_names=("x",), model=FullDisk())
    with pytest.raises((OSError, KinesymError)):  # kinesym.io reports it as an OutputError
        SkillLibrary({"pick": library["pick"], "place": broken}).save(d)  # type: ignore[dict-item]
    assert (d / "skills.json").read_bytes() == before
    assert sorted(p.name for p in d.parent.iterdir()) == ["keep"]  # no temporary left behind
