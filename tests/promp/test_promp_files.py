"""Model and demonstration files: round trips and every kind of bad file."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from kinesym.errors import ModelFileError
from kinesym.io import save_npz
from kinesym.promp import ProMP, load_demonstrations, save_demonstrations
from kinesym.types import Demonstration


def test_model_save_load_round_trip(tmp_path, model, demos):
    post = model.condition(range(9), demos[0].object_state)
    for m in (model, post):
        path = m.save(tmp_path / "m.npz")
        back = ProMP.load(path)
        np.testing.assert_array_equal(back.weight_mean, m.weight_mean)
        np.testing.assert_array_equal(back.weight_cov, m.weight_cov)
        np.testing.assert_array_equal(back.noise_var_, m.noise_var_)
        assert back.dim_names_ == m.dim_names_ and back.n_basis == m.n_basis
        assert back.duration_mean_ == pytest.approx(m.duration_mean_)
        assert back.conditioned_on == m.conditioned_on
        z = np.linspace(0, 1, 7)
        np.testing.assert_allclose(back.std_trajectory(z), m.std_trajectory(z))
    # the last file written was the posterior: its conditioning record survives
    again = ProMP.load(tmp_path / "m.npz")
    assert again.conditioned_on and again.conditioned_on[0]["mode"] == "trajectory"


def _corrupt_cases(tmp_path, model):
    good = model.save(tmp_path / "good.npz")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:200])
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, weight_mean=np.zeros(3))
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, __kinesym__=np.array('{"format": "kinesym", "kind": "promp", "version": 1}'),
             weight_mean=np.array([{"a": 1}], dtype=object))
    other_kind = save_npz(tmp_path / "kind.npz", "demonstrations", {"x": np.zeros(2)})
    other_version = save_npz(tmp_path / "version.npz", "promp", {"x": np.zeros(2)}, version=99)
    arrays = {"weight_mean": model.weight_mean[:-1], "weight_cov": model.weight_cov,
              "noise_var": model.noise_var_, "durations": model.durations_}
    meta = {"n_basis": model.n_basis, "width": 1.0, "ridge": 1e-6, "prior_strength": 2.0,
            "dim_names": list(model.dim_names_), "n_demos": 3}
    bad_shape = save_npz(tmp_path / "shape.npz", "promp", arrays, meta)
    bad_meta = save_npz(tmp_path / "meta.npz", "promp", {**arrays, "weight_mean": model.weight_mean},
                        {**meta, "n_basis": 0})
    not_zip = tmp_path / "text.npz"
    not_zip.write_text("hello")
    return [tmp_path / "missing.npz", truncated, foreign, pickled, other_kind, other_version,
            bad_shape, bad_meta, not_zip]


def test_every_bad_model_file_raises_model_file_error(tmp_path, model):
    for path in _corrupt_cases(tmp_path, model):
        with pytest.raises(ModelFileError):
            ProMP.load(path)
    assert zipfile.is_zipfile(tmp_path / "good.npz")


def test_demonstrations_round_trip_ragged_with_extras(tmp_path):
    rng = np.random.default_rng(0)
    demos = [
        Demonstration(t=np.linspace(0, 2, 30), object_state=rng.normal(size=9), joints=rng.normal(size=(30, 7)),
                      extra={"ee": rng.normal(size=(30, 3))}, meta={"seed": 1}),
        Demonstration(t=np.linspace(0.5, 3, 45), object_state=rng.normal(size=(45, 9)),
                      joints=rng.normal(size=(45, 7)), extra={"ee": rng.normal(size=(45, 3))}, meta={"seed": 2}),
    ]
    path = save_demonstrations(tmp_path / "d.npz", demos, meta={"source": "test"})
    back = load_demonstrations(path)
    assert len(back) == 2
    for a, b in zip(demos, back, strict=True):
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_array_equal(a.joints, b.joints)
        assert a.object_state.shape == b.object_state.shape
        np.testing.assert_array_equal(a.object_state, b.object_state)
        np.testing.assert_array_equal(a.extra["ee"], b.extra["ee"])
        assert a.meta == b.meta


def test_bad_demonstrations_file_raises(tmp_path, model):
    with pytest.raises(ModelFileError):
        load_demonstrations(model.save(tmp_path / "model.npz"))  # a model is not a demo set
    broken = save_npz(tmp_path / "broken.npz", "demonstrations",
                      {"t": np.zeros(4), "joints": np.zeros((4, 7)), "object_state": np.zeros((4, 9)),
                       "object_constant": np.array([True]), "offsets": np.array([0, 9])},
                      {"n_demos": 1, "dim_names": [f"y{i}" for i in range(16)]})
    with pytest.raises(ModelFileError, match="offsets"):
        load_demonstrations(broken)
