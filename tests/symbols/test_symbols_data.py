"""Option data: determinism across jobs, files, and malformed data sets."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.errors import DataSetError, DomainError, InvalidParameterError, ModelFileError
from kinesym.symbols import OptionDataset, collect
from kinesym.symbols.data import check_dataset_domain


def test_collection_depends_on_the_seed_not_on_jobs():
    a = collect(make_domain("treasure"), 700, seed=3, jobs=1, episode_length=50)
    b = collect(make_domain("treasure"), 700, seed=3, jobs=2, episode_length=50)
    c = collect(make_domain("treasure"), 700, seed=4, jobs=1, episode_length=50)
    assert len(a) == len(b) == 700
    for name in ("s", "s_next", "option", "reward", "available", "episode"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.s_next, c.s_next)


def test_labels_match_the_domain_and_executed_options_were_available():
    data = collect(make_domain("playroom"), 300, seed=0)
    env = make_domain("playroom")
    rows = np.arange(len(data))
    assert data.available[rows, data.option].all()
    for i in (0, 17, 150):
        np.testing.assert_array_equal(data.available[i], env.available(data.s[i]))
    assert data.transition(5).option == data.options[data.option[5]]


def test_save_load_round_trip_and_malformed_files(tmp_path):
    data = collect(make_domain("playroom"), 200, seed=1)
    data.save(tmp_path / "d.npz")
    back = OptionDataset.load(tmp_path / "d.npz")
    np.testing.assert_array_equal(back.s_next, data.s_next)
    assert back.meta["seed"] == 1 and back.domain == "playroom"
    with pytest.raises(ModelFileError):
        OptionDataset.load(tmp_path / "nothing.npz")
    bad = data.s.copy()
    bad[7, 3] = np.nan
    with pytest.raises(DataSetError, match="sample 7"):
        OptionDataset(data.domain, data.state_names, data.options, bad, data.option, data.reward,
                      data.s_next, data.done, data.available, data.episode)
    with pytest.raises(DataSetError, match="available"):
        OptionDataset(data.domain, data.state_names, data.options, data.s, data.option, data.reward,
                      data.s_next, data.done, data.available[:, :3], data.episode)
    with pytest.raises(DataSetError, match="not 'treasure'"):
        check_dataset_domain(data, make_domain("treasure"))


def test_bad_arguments_raise_specific_errors():
    with pytest.raises(DomainError, match="unknown domain"):
        collect(make_domain("chess"), 10)
    with pytest.raises(InvalidParameterError, match="n_samples"):
        collect(make_domain("playroom"), 0)
    with pytest.raises(InvalidParameterError, match="backend"):
        collect(make_domain("playroom"), 10, backend="dask", jobs=2)


def test_ray_backend_without_ray_is_a_dependency_error():
    import importlib.util

    from kinesym.errors import DependencyError

    if importlib.util.find_spec("ray") is not None:
        return  # the real Ray path is tested in test_symbols_ray_backend.py
    with pytest.raises(DependencyError, match=r"\[ray\]"):
        collect(make_domain("playroom"), 10, jobs=2, backend="ray")
