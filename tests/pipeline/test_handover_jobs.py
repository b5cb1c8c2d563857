"""``kinesym handover`` end to end with its directions in two processes: the same trials as in one."""

from __future__ import annotations

import json

import pytest

from kinesym.errors import InvalidParameterError
from kinesym.pipeline.handover_jobs import run_directions
from kinesym.pipeline.handover_run import HandoverConfig, run_direction, run_handover

CFG = HandoverConfig(seed=2, n_demos=4, n_trials=1, baselines=False)


def test_two_processes_give_the_trials_of_one(tmp_path):
    report = run_handover(CFG, tmp_path / "two", jobs=2, use_cache=False)
    doc = json.loads((tmp_path / "two" / "report.json").read_text())
    assert doc["success_rate_by_direction"].keys() == {"give", "take"}
    for name in ("report.json", "phase.png", "trajectories.png", "fluency.png", "handover.gif", "index.html"):
        assert (tmp_path / "two" / name).is_file(), name
    alone = run_direction(CFG, "take", tmp_path / "one", record=False, use_cache=False)
    assert [t.to_dict() for t in report.trials if t.direction == "take"] == [t.to_dict() for t in alone.results]
    assert alone.example is not None and alone.example[1].shape == (len(alone.example[0].frames), 3)


@pytest.mark.parametrize("jobs", [0, -2, 1.5, True])
def test_bad_jobs_refused(tmp_path, jobs):
    with pytest.raises(InvalidParameterError):
        run_directions(CFG, tmp_path, jobs=jobs)


def test_a_cached_model_gives_the_trials_of_a_taught_one(tmp_path, monkeypatch):
    from kinesym.pipeline.handover_cache import model_key

    monkeypatch.setenv("KINESYM_CACHE", str(tmp_path / "cache"))
    taught = run_direction(CFG, "give", tmp_path / "a", record=False)
    assert (tmp_path / "cache" / model_key(CFG, "give") / "promp.npz").is_file()
    loaded = run_direction(CFG, "give", tmp_path / "b", record=False)
    assert not loaded.model.demo_logs and taught.model.demo_logs  # the second run did not teach
    assert [t.to_dict() for t in loaded.results] == [t.to_dict() for t in taught.results]
    assert model_key(CFG, "give") != model_key(HandoverConfig(seed=3, n_demos=4), "give")
