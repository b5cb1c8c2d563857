"""A small collab chain in physics: collect -> learn -> PPDDL/PDDL -> plan -> execute reaches the goal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kinesym.errors import InvalidParameterError
from kinesym.pipeline.domains import make_domain


@pytest.fixture(scope="session")
def skills_dir():
    """The skill library, taught once into the domain's cache (``$KINESYM_CACHE``) and reused."""
    return make_domain("tabletop").skills_dir()


def test_small_chain_learns_the_handover_and_executes_it(tmp_path, skills_dir):
    from pathlib import Path

    from pddl import parse_domain, parse_problem
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    from kinesym.pipeline.collab import CollabConfig, run_collab

    # one green object on the partner's side; the robot may ask, pick and place: the learner must
    # find "green on the far side", "green in reach", "green in the gripper", "green in left_tray"
    cfg = CollabConfig(out=tmp_path, seed=1, task="sort", colors=("green",), regions=("left_tray",),
                       samples=48, episodes=1, jobs=1, skills=Path(skills_dir), min_samples=3)
    result = run_collab(cfg, plots=True)
    report = json.loads((tmp_path / "report.json").read_text())
    body = report.get("data", report)
    for key in ("n_samples", "n_partitions", "n_symbols", "n_operators", "success_rate", "episodes", "seconds",
                "predicted_success", "partner", "recognition", "recognition_ms_per_frame"):
        assert key in body, key
    assert body["partner"] == "helpful" and set(body["recognition"]) == {f"{k / 10:.1f}" for k in range(1, 11)}
    ep = result.episodes[0]
    assert ep.success, ep.reason  # judged from physics: green rests in the left tray
    assert ep.options_executed[-1] == "place_left_tray" and "request_green" in ep.options_executed
    row = body["episodes"][0]
    for key in ("partner_actions", "requests", "contacts_outside_exchange", "min_partner_distance_m"):
        assert key in row, key
    assert row["contacts_outside_exchange"] == 0 and row["requests"][0]["answer"] == "passed"
    assert {"reach", "place"} <= {a["primitive"] for a in row["partner_actions"]}
    fluency_keys = {"human_idle_s", "robot_idle_s", "concurrent_activity", "functional_delay_s", "team_time_s"}
    assert set(body["fluency"]) == fluency_keys and set(row["fluency"]) == fluency_keys
    assert 0.0 <= row["fluency"]["concurrent_activity"] <= 1.0 and row["fluency"]["team_time_s"] > 0
    # one episode: no other episode to learn the partner's primitives from, so nothing is recognised
    finished = [a for a in row["partner_actions"] if a["t_end"] is not None]
    assert finished and all(a["recognised_as"] == "none" for a in finished)
    assert body["recognition"]["1.0"] == 0.0
    assert ep.predicted_success > 0.3  # a plan the model believes in (48 samples: few of each outcome)
    readings = set(result.symbols.values())
    assert {"green not visible (in the gripper)", "green on the far side", "green in left_tray"} <= readings
    # the determinized files parse and Fast Downward solves them
    model = tmp_path / "model"
    dom, prob = parse_domain(model / "domain.pddl"), parse_problem(model / "problem.pddl")
    assert any(a.name.startswith("request_green") for a in dom.actions) and prob.goal is not None
    get_environment().credits_stream = None
    up = PDDLReader().parse_problem(str(model / "domain.pddl"), str(model / "problem.pddl"))
    with OneshotPlanner(name="fast-downward-opt") as planner:
        plan = planner.solve(up).plan
    assert [a.action.name for a in plan.actions][-1].startswith("place_left_tray")
    assert (tmp_path / "index.html").is_file() and (tmp_path / "plots" / "symbols.png").is_file()


def test_bad_config_is_refused():
    from kinesym.pipeline.collab import CollabConfig

    with pytest.raises(InvalidParameterError):
        CollabConfig(out="x", episodes=0)


def test_skills_not_given_are_copied_from_the_cache_not_taught_again(tmp_path, skills_dir):
    from kinesym.pipeline.collab import CollabConfig, teach_or_load_skills

    out = teach_or_load_skills(CollabConfig(out=tmp_path, seed=0))
    assert out == tmp_path / "skills"
    cached = sorted(p for p in Path(skills_dir).iterdir() if p.is_file())
    assert cached and [p.name for p in cached] == sorted(p.name for p in out.iterdir())
    assert all((out / p.name).read_bytes() == p.read_bytes() for p in cached)
