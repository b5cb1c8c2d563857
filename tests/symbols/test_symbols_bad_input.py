"""Malformed data sets and arguments raise specific KinesymErrors; tiny data never crashes the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.domains import make_domain
from kinesym.errors import DataSetError, DomainError, InvalidParameterError, KinesymError
from kinesym.ownership import DIR_MARKER, manifest_text, read_manifest
from kinesym.symbols import OptionDataset, collect, learn_model


@pytest.fixture(scope="module")
def data():
    return collect(make_domain("treasure"), 120, seed=4)


def _replace(data, **kw):
    fields = dict(domain=data.domain, state_names=data.state_names, options=data.options, s=data.s,
                  option=data.option, reward=data.reward, s_next=data.s_next, done=data.done,
                  available=data.available, episode=data.episode, meta=data.meta)
    return OptionDataset(**{**fields, **kw})


def test_non_numeric_arrays_are_data_set_errors(data):
    with pytest.raises(DataSetError, match="numeric"):
        _replace(data, s=np.full(data.s.shape, "a"))
    with pytest.raises(DataSetError, match="available"):
        _replace(data, available=np.full(data.available.shape, "x"))
    with pytest.raises(DataSetError, match="done"):
        _replace(data, done=np.full(data.done.shape, 0.5))
    # lists and 0/1 integers are fine
    ok = _replace(data, s=data.s.tolist(), available=data.available.astype(int))
    assert ok.s.dtype == float and ok.available.dtype == bool


def test_foreign_domain_is_refused_by_the_registry_and_by_learn(data, tmp_path):
    from kinesym.pipeline.domains import dataset_domain

    foreign = _replace(data, domain="no_such_domain")
    with pytest.raises(DataSetError, match="not 'treasure'"):
        learn_model(foreign, domain=make_domain("treasure"))
    foreign.save(tmp_path / "f.npz")
    # the file is well-formed: which names are domains is the registry's business, not the loader's
    loaded = OptionDataset.load(tmp_path / "f.npz")
    with pytest.raises(DataSetError, match="unknown domain"):
        dataset_domain(loaded)
    assert dataset_domain(data).name == "treasure"
    renamed = _replace(data, options=tuple(f"o{i}" for i in range(len(data.options))))
    with pytest.raises(DataSetError, match="differ"):
        learn_model(renamed, domain=make_domain("treasure"))
    with pytest.raises(InvalidParameterError, match="OptionDomain"):
        collect("treasure", 10)


@pytest.mark.parametrize("kwargs", [{"seed": -1}, {"seed": "a"}, {"n_samples": 10.5}, {"n_samples": "9"},
                                    {"jobs": 0}, {"episode_length": 0}])
def test_collect_rejects_bad_arguments(kwargs):
    args = {"domain": make_domain("treasure"), "n_samples": 10, **kwargs}
    with pytest.raises(InvalidParameterError):
        collect(**args)


@pytest.mark.parametrize("kwargs", [{"seed": -1}, {"seed": 1.5}, {"jobs": 0}, {"min_samples": 2.5}])
def test_learn_rejects_bad_arguments(data, kwargs):
    with pytest.raises(InvalidParameterError):
        learn_model(data, **kwargs)
    with pytest.raises(DataSetError):
        learn_model({"s": data.s})


def test_model_grounding_rejects_non_finite_states(data):
    model = learn_model(data, seed=0)
    for bad in (np.full(9, np.nan), "abc", np.zeros(3)):
        with pytest.raises(DomainError):
            model.abstract_state(bad)
    with pytest.raises(DomainError):
        model.label(np.full((2, 9), np.inf))
    assert isinstance(model.abstract_state(list(data.s[0])), frozenset)


def test_learn_cli_on_tiny_data_writes_the_model_and_warns(tmp_path, capsys):
    out = tmp_path / "m"
    (out).mkdir()
    (out / "problem.json").write_text("{}")
    argv = ["symbols", "learn", "--domain", "playroom", "--samples", "50", "--out", str(out)]
    assert main(argv) == 2  # a file kinesym did not write is the user's: refused without --force
    capsys.readouterr()
    # a stale problem an earlier run wrote (listed in the directory's manifest) must not survive
    (out / "problem.json").unlink()
    assert main(argv) == 0
    capsys.readouterr()
    (out / "problem.json").write_text("{}")
    (out / DIR_MARKER).write_text(manifest_text(read_manifest(out) | {"problem.json"}))
    assert main(argv) == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["n_samples"] == 50 and payload["warning"]
    for name in ("model.npz", "stats.json", "domain.ppddl", "domain.pddl"):
        assert (out / name).is_file(), name
    assert not (out / "problem.json").exists()
    assert main(["plan", str(out), "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "problem.json" in err[0]


def test_every_failure_is_a_kinesym_error(data):
    for bad in ({"s": data.s[:, :3]}, {"reward": np.full(len(data), np.nan)}, {"option": data.option + 99}):
        with pytest.raises(KinesymError):
            _replace(data, **bad)


def test_unwritable_outputs_exit_2_with_one_line(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    for argv in (["symbols", "collect", "--domain", "treasure", "--samples", "5", "--out", str(blocker / "d.npz")],
                 ["domains", "render", "--domain", "treasure", "--out", str(blocker / "r.png")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1].startswith("kinesym") and "cannot write" in err[-1] and "Traceback" not in "".join(err)


def test_malformed_metadata_is_a_data_set_error(data, tmp_path):
    from kinesym.io import load_npz, save_npz

    data.save(tmp_path / "ok.npz")
    arrays, meta = load_npz(tmp_path / "ok.npz", "option-data")
    for bad in ({"domain": ["treasure"]}, {"state_names": 5}, {"options": None}):
        save_npz(tmp_path / "bad.npz", "option-data", arrays, {**meta, **bad})
        with pytest.raises(DataSetError):
            OptionDataset.load(tmp_path / "bad.npz")
