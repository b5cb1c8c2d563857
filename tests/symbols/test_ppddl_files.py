"""The PPDDL/PDDL text writers: the pddl package parses them, Fast Downward solves them."""

from __future__ import annotations

import importlib.util
from decimal import Decimal
from pathlib import Path

import pytest

from kinesym.errors import InvalidParameterError
from kinesym.io import atomic_write_text
from kinesym.planning.pddl_text import pddl_domain, pddl_names, pddl_problem, ppddl_domain
from kinesym.planning.problem_io import load_problem, save_problem
from kinesym.types import Operator, PlanningProblem

_conftest = Path(__file__).parents[1] / "planning" / "conftest.py"
_spec = importlib.util.spec_from_file_location("corridor_conftest", _conftest)
corridor = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(corridor)


def sexp(text: str):
    """Minimal s-expression reader (for checking PPDDL, which the pddl package does not read)."""
    tokens = text.replace("(", " ( ").replace(")", " ) ").split()
    stack: list[list] = [[]]
    for tok in tokens:
        if tok == "(":
            stack.append([])
        elif tok == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    assert len(stack) == 1, "unbalanced parentheses"
    return stack[0][0]


def test_ppddl_has_one_probabilistic_action_per_operator():
    pb = corridor.corridor_problem()
    tree = sexp(ppddl_domain(pb, "corridor"))
    assert tree[:2] == ["define", ["domain", "corridor"]]
    assert [":requirements", ":strips", ":probabilistic-effects", ":rewards"] in tree
    actions = {a[1]: a for a in tree if a and a[0] == ":action"}
    assert set(actions) == {op.name for op in pb.operators}
    open_effect = actions["open_0"][actions["open_0"].index(":effect") + 1]
    assert open_effect[0] == "probabilistic"
    probs = [Decimal(x) for x in open_effect[1::2]]
    assert probs == [Decimal("0.8"), Decimal("0.2")]
    assert ["decrease", ["reward"], "1"] in open_effect[2]
    assert ["not", ["door_closed"]] in open_effect[2] and ["door_open"] in open_effect[2]


def test_missing_mass_is_written_as_a_notfailed_failure_outcome():
    pb = corridor.corridor_problem()
    ops = tuple(
        Operator(op.name, op.option, op.precondition | {"notfailed"}, op.outcomes[:1], op.partition)
        for op in pb.operators
    )
    pb = PlanningProblem(
        pb.name, (*pb.predicates, "notfailed"), ops, pb.init | {"notfailed"}, pb.goal
    )
    tree = sexp(ppddl_domain(pb, "corridor", digits=3))
    actions = {a[1]: a for a in tree if a and a[0] == ":action"}
    effect = actions["open_0"][actions["open_0"].index(":effect") + 1]
    assert effect[1::2] == ["0.8", "0.2"]
    assert effect[4] == ["and", ["not", ["notfailed"]], ["decrease", ["reward"], "1"]]
    to_key = actions["to_key_0"][actions["to_key_0"].index(":effect") + 1]
    assert to_key[1::2] == ["1"]  # certain outcomes get no failure branch
    assert ["notfailed"] in actions["to_key_0"][actions["to_key_0"].index(":precondition") + 1]


def test_determinization_parses_with_pddl_package_and_solves_with_fast_downward(tmp_path):
    from pddl import parse_domain, parse_problem
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    pb = corridor.corridor_problem()
    atomic_write_text(tmp_path / "domain.pddl", pddl_domain(pb, "corridor"))
    atomic_write_text(tmp_path / "problem.pddl", pddl_problem(pb, "corridor"))
    dom = parse_domain(tmp_path / "domain.pddl")
    prob = parse_problem(tmp_path / "problem.pddl")
    assert {a.name for a in dom.actions} == {f"{op.name}__o0" for op in pb.operators}
    assert {str(g) for g in [prob.goal]} == {"(x_goal)"}
    get_environment().credits_stream = None
    up = PDDLReader().parse_problem(str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl"))
    with OneshotPlanner(name="fast-downward-opt") as planner:
        plan = planner.solve(up).plan
    assert [a.action.name for a in plan.actions] == [
        "to_key_0__o0",
        "to_door_1__o0",
        "open_0__o0",
        "to_goal_0__o0",
    ]


def test_problem_json_round_trips(tmp_path):
    pb = corridor.corridor_problem()
    save_problem(tmp_path / "problem.json", pb, {"domain": "corridor"})
    back, meta = load_problem(tmp_path / "problem.json")
    assert back == pb and meta == {"domain": "corridor"}


def test_names_are_made_pddl_identifiers():
    names = pddl_names(["Light On", "light_on", "3rd", "a(b)"])
    assert names == {
        "Light On": "light_on",
        "light_on": "light_on_2",
        "3rd": "s_3rd",
        "a(b)": "a_b",
    }
    pb = corridor.corridor_problem()
    bad = PlanningProblem(pb.name, (*pb.predicates, "Bad Name"), pb.operators, pb.init, pb.goal)
    with pytest.raises(InvalidParameterError, match="identifiers"):
        ppddl_domain(bad, "corridor")
