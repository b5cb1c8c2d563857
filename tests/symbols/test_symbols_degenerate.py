"""Degenerate data never crash learning; bad input raises specific errors."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.errors import DataSetError, InvalidParameterError
from kinesym.symbols import OptionDataset, collect, compute_factors, learn_model, partition_options


@pytest.mark.parametrize("n", [2, 12, 60])
def test_tiny_data_sets_give_a_model_with_reasons(n):
    data = collect(make_domain("treasure"), n, seed=0, episode_length=30)
    model = learn_model(data, seed=0)
    assert model.stats["n_samples"] == n
    assert model.stats["n_operators"] == len(model.operators)
    for s in data.s:
        assert isinstance(model.abstract_state(s), frozenset)
    if n < 60:
        assert model.stats["n_skipped"] >= 1  # the tiny groups are skipped with a reason


def test_options_never_executed_and_single_samples_per_mask_are_skipped():
    data = collect(make_domain("playroom"), 400, seed=2)
    keep = data.option != data.options.index("move_marker_bell")
    idx = np.flatnonzero(keep)
    once = np.flatnonzero(data.option == data.options.index("interact_light"))[:1]
    idx = np.sort(np.concatenate([idx[data.option[idx] != data.options.index("interact_light")], once]))
    sub = OptionDataset(data.domain, data.state_names, data.options, data.s[idx], data.option[idx],
                        data.reward[idx], data.s_next[idx], data.done[idx], data.available[idx],
                        data.episode[idx])
    result = partition_options(sub, min_samples=5)
    assert any("move_marker_bell: never executed" in r for r in result.skipped)
    assert not any(data.options[p.option] == "move_marker_bell" for p in result.partitions)
    model = learn_model(sub, seed=0)
    assert all(op.option != "move_marker_bell" for op in model.operators)
    assert compute_factors(result.partitions, len(sub.state_names)) == model.factors


def test_learning_rejects_bad_arguments():
    data = collect(make_domain("playroom"), 50, seed=0)
    with pytest.raises(DataSetError):
        learn_model(data.subset(1))
    with pytest.raises(InvalidParameterError, match="precondition_threshold"):
        learn_model(data, precondition_threshold=1.5)
    with pytest.raises(InvalidParameterError, match="min_samples"):
        learn_model(data, min_samples=1)


def test_learning_depends_on_the_seed_not_on_jobs():
    data = collect(make_domain("playroom"), 3000, seed=5)
    a = learn_model(data, seed=1, jobs=1)
    b = learn_model(data, seed=1, jobs=2)
    assert a.operators == b.operators
    assert [s.name for s in a.symbols] == [s.name for s in b.symbols]
