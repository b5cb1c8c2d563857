"""Playroom end to end at a small sample count: collect, learn, write files, plan, execute.

The learned model's own goal (the monkey cries) needs far more data than a test can
afford (a random explorer makes the monkey cry about once per 1 600 options), so this test
asks for a goal the data covers: the light on, judged in the simulator's real state.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.domains import make_domain
from kinesym.planning import evaluate, make_controller, plan
from kinesym.planning.problem_io import load_problem
from kinesym.symbols import collect, learn_model
from kinesym.symbols.ppddl import abstraction, write_planning_files

LIGHT = 31  # index of "light" in the Playroom state


@pytest.fixture(scope="module")
def playroom_dir(tmp_path_factory):
    data = collect(make_domain("playroom"), 6000, seed=0)
    model = learn_model(data, seed=0)
    out = tmp_path_factory.mktemp("playroom_model")
    model.save(out)
    lit = data.s_next[np.flatnonzero(data.s_next[:, LIGHT] > 0.5)[0]]
    light_on = [x for x in model.abstract_state(lit) if model.symbol(x).variables == (LIGHT,)]
    write_planning_files(
        model, out, domain=make_domain("playroom"), seed=0, goal=light_on, data=data
    )
    return out, model


def test_learned_files_parse_and_fast_downward_plans_them(playroom_dir):
    from pddl import parse_domain, parse_problem

    out, _ = playroom_dir
    domain = parse_domain(out / "domain.pddl")
    problem = parse_problem(out / "problem.pddl")
    assert len(domain.actions) >= 20 and problem.goal is not None
    pb, _ = load_problem(out / "problem.json")
    fd, vi = plan(pb, "fd"), plan(pb, "vi")
    assert fd.plan[-1].startswith("interact_light")
    # the closed-loop optimum can only beat the most probable open-loop outcome sequence
    assert (
        0.0
        < fd.extra["outcome_probability"]
        <= fd.success_probability
        <= vi.success_probability + 1e-9
    )
    assert vi.seconds < 5.0 and fd.seconds < 10.0


def test_closed_loop_execution_reports_real_light_success(playroom_dir):
    out, model = playroom_dir
    pb, meta = load_problem(out / "problem.json")
    abstract = abstraction(model, {m: p for p, m in meta["symbols"].items()})
    report = evaluate(
        make_domain("playroom"),
        make_controller(pb, "vi"),
        abstract,
        trials=6,
        seed=100,
        max_options=12,
        goal_test=lambda s: s[LIGHT] > 0.5,
    )
    # how often depends on the learned model (see benchmarks/planning_bench.py); here:
    # the report is consistent with its episodes, and successes really lit the light
    assert report.trials == 6
    assert report.success_rate == sum(e.reason == "goal" for e in report.episodes) / 6
    assert all(e.options[-1] == "interact_light" for e in report.episodes if e.success)


def test_plan_cli_executes_and_prints_json(playroom_dir, capsys):
    out, _ = playroom_dir
    assert (
        main(["plan", str(out), "--execute", "--trials", "3", "--max-options", "12", "--json"]) == 0
    )
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["trials"] == 3 and 0.0 <= payload["success_rate"] <= 1.0
    assert payload["goal_test"] == "goal symbols hold" and payload["closed_loop"] is True
    assert {"plan", "success_probability", "success_rate", "trials"} <= set(payload)
