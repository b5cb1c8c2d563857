"""``kinesym plan DIR`` on a problem directory: JSON output, plan files, plots, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.planning.problem_io import save_problem
from kinesym.types import PlanningProblem


@pytest.fixture
def model_dir(tmp_path, problem):
    save_problem(tmp_path / "problem.json", problem, {"domain": "corridor", "symbols": {}})
    return tmp_path


@pytest.mark.parametrize("name", ["vi", "pyperplan"])
def test_plan_json_last_line(model_dir, capsys, name):
    assert main(["plan", str(model_dir), "--planner", name, "--json"]) == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["plan"] == ["to_key_0", "to_door_1", "open_0", "to_goal_0"]
    assert payload["success_probability"] == pytest.approx(1.0 if name == "vi" else 0.8)
    assert payload["success_rate"] is None and payload["trials"] is None


def test_saved_plan_file_is_read_back_and_plot_written(model_dir, capsys):
    plan_file, png = model_dir / "plan.txt", model_dir / "graph.png"
    assert (
        main(
            [
                "plan",
                str(model_dir),
                "--planner",
                "fd",
                "--save-plan",
                str(plan_file),
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    assert png.stat().st_size > 5000
    assert plan_file.read_text().startswith("(to_key_0__o0)\n")
    capsys.readouterr()
    assert main(["plan", str(model_dir), "--plan", str(plan_file), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["planner"] == "plan-file" and payload["success_probability"] == pytest.approx(
        0.8
    )


def test_bad_input_exits_2_with_one_line(tmp_path, model_dir, problem, capsys):
    assert main(["plan", str(tmp_path / "missing")]) == 2
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["plan", str(empty)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("kinesym plan: error:") and "problem.json" in err[-1]
    # another version of the file format
    doc = json.loads((model_dir / "problem.json").read_text())
    doc["version"] = 99
    (empty / "problem.json").write_text(json.dumps(doc))
    assert main(["plan", str(empty)]) == 2
    assert "version" in capsys.readouterr().err
    # an unsolvable goal
    stuck = PlanningProblem(
        problem.name, problem.predicates, problem.operators[1:], problem.init, problem.goal
    )
    save_problem(empty / "problem.json", stuck, {})
    assert main(["plan", str(empty), "--planner", "fd"]) == 2
    assert "unreachable" in capsys.readouterr().err


def test_a_model_of_another_version_is_refused_before_planning(model_dir, capsys):
    from kinesym.io import save_npz

    save_npz(model_dir / "model.npz", "symbolic-model", {"x": np.zeros(1)}, {}, version=99)
    assert main(["plan", str(model_dir), "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "version" in err[0] and "model.npz" in err[0]
