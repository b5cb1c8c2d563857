"""``kinesym plan DIR``: plan on a learned model's problem, optionally execute it in the simulator.

DIR is what ``kinesym symbols learn --out DIR`` wrote (``problem.json`` plus the model).
The last stdout line (with ``--json``) is ``{"plan": [...], "success_probability": p,
"success_rate": r, "trials": K, ...}``; ``success_rate`` and ``trials`` are null without
``--execute``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kinesym.cli._common import add_seed, console, emit_json
from kinesym.cli.symbols import os_errors_as_kinesym
from kinesym.errors import InvalidParameterError, ModelFileError
from kinesym.planning import execute
from kinesym.planning.planfile import read_plan_file, write_plan_file
from kinesym.planning.planner import (
    PLANNERS,
    OpenLoopController,
    make_controller,
    plan,
    plan_success_probability,
)
from kinesym.planning.prediction import predicted_success
from kinesym.planning.problem_io import load_problem


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand."""
    p = subparsers.add_parser("plan", help="plan on a learned symbolic model and execute the plan")
    p.add_argument(
        "dir", type=Path, help="model directory written by `kinesym symbols learn --out`"
    )
    p.add_argument(
        "--planner",
        choices=PLANNERS,
        default="vi",
        help="vi (exact), fd (Fast Downward), pyperplan",
    )
    p.add_argument(
        "--plan", type=Path, default=None, metavar="FILE", help="execute this plan file open loop"
    )
    p.add_argument(
        "--save-plan", type=Path, default=None, metavar="FILE", help="write the plan (FD format)"
    )
    p.add_argument(
        "--execute", action="store_true", help="run the plan/policy in the domain simulator"
    )
    p.add_argument(
        "--open-loop", action="store_true", help="execute the plan without re-estimating the state"
    )
    p.add_argument("--trials", type=int, default=50, help="episodes to execute (default 50)")
    p.add_argument(
        "--max-options", type=int, default=200, help="option budget per episode (default 200)"
    )
    add_seed(p)
    p.add_argument("--json", action="store_true", help="print one JSON line on stdout")
    p.add_argument(
        "--plot", type=Path, default=None, metavar="PNG", help="draw the plan/policy graph"
    )
    p.set_defaults(handler=os_errors_as_kinesym(run))


def _load_model(directory: Path) -> Any:
    """The model in ``directory`` (ModelFileError if missing, foreign or of another version)."""
    from kinesym.symbols import SymbolicModel

    return SymbolicModel.load(directory)


def _execution_glue(directory: Path, meta: dict[str, Any], model: Any = None) -> tuple[Any, Any]:
    """The domain simulator and the abstraction of the model stored in ``directory``."""
    from kinesym.pipeline.domains import make_domain
    from kinesym.symbols.ppddl import abstraction

    if not meta.get("domain"):
        raise ModelFileError(f"{directory}/problem.json names no domain to execute in")
    model = _load_model(directory) if model is None else model
    names = {model_name: pddl for pddl, model_name in dict(meta.get("symbols") or {}).items()}
    config = dict(meta.get("domain_config") or {})
    check_stored_resources(directory, meta["domain"], config)
    return make_domain(meta["domain"], **config), abstraction(model, names)


def check_stored_resources(directory: Path, domain: str, config: dict[str, Any]) -> None:
    """A stored model executes with the resources it was learned with, never with new ones.

    A domain keyword naming a directory (``*_dir``, e.g. the tabletop's ``skills_dir``) that
    defaults to None would make the domain build that resource afresh (teach a skill library
    into the cache): for a stored model it must be recorded and exist, else ``ModelFileError``.
    """
    import inspect

    from kinesym.pipeline.domains import DOMAINS

    cls = DOMAINS.get(domain)
    if cls is None:
        return
    for name, param in inspect.signature(cls.__init__).parameters.items():
        if not name.endswith("_dir") or param.default is not None:
            continue
        what = name.removesuffix("_dir").replace("_", " ")
        value = config.get(name)
        if value is None:
            raise ModelFileError(f"{directory}/problem.json: field 'domain_config.{name}' is null: the model does "
                                 f"not name the {what} library it was learned with; give a model whose {what} "
                                 "library is recorded (kinesym does not build a new one for a stored model)")
        if not isinstance(value, str) or not Path(value).is_dir():
            raise ModelFileError(f"{directory}/problem.json: field 'domain_config.{name}': the {what} library "
                                 f"{str(value)[:200]!r} does not exist")


def check_directory_consistent(directory: Path, problem: Any, meta: dict[str, Any], model: Any) -> None:
    """``problem.json`` and ``model.npz`` of one directory come from the same model.

    Same domain, same kinesym writer, every predicate's model symbol defined by the model,
    every operator's option one of the model's options (``ModelFileError`` otherwise).
    """
    from kinesym.io import file_writer
    from kinesym.validate import check_agree, check_subset

    prob_file, model_file = directory / "problem.json", directory / "model.npz"
    check_agree({str(prob_file): {"domain": meta.get("domain"), "writer": file_writer(prob_file)},
                 str(model_file): {"domain": model.domain_name, "writer": file_writer(model_file)}},
                ("domain", "writer"))
    check_subset(str(prob_file), "meta.symbols", dict(meta.get("symbols") or {}).values(),
                 str(model_file), (s.name for s in model.symbols))
    check_subset(str(prob_file), "problem.operators[].option", (op.option for op in problem.operators),
                 str(model_file), model.options)


def run(args: argparse.Namespace) -> int:
    """Handler of ``kinesym plan``."""
    directory: Path = args.dir
    if not directory.is_dir():
        raise ModelFileError(f"{directory}: no such model directory")
    if args.trials < 1:
        raise InvalidParameterError(f"--trials must be >= 1, got {args.trials}")
    if not (directory / "problem.json").is_file():
        hint = " (too little data to ground a goal?)" if (directory / "domain.ppddl").is_file() else ""
        raise ModelFileError(f"{directory / 'problem.json'}: no such file{hint}")
    problem, meta = load_problem(directory / "problem.json")
    # a model written by another kinesym version is refused up front, not only at execution
    model = _load_model(directory) if (directory / "model.npz").exists() else None
    if model is not None:
        check_directory_consistent(directory, problem, meta, model)
    payload: dict[str, Any] = {"planner": args.planner, "domain": meta.get("domain")}
    if args.execute and meta.get("domain"):  # before any output: a model that cannot be executed fails first
        check_stored_resources(directory, meta["domain"], dict(meta.get("domain_config") or {}))
    if args.plan is not None:
        operators = read_plan_file(args.plan, problem)
        names = [op.name for op in operators]
        actions = names
        success_p = plan_success_probability(problem, operators, problem.init)
        payload["planner"] = "plan-file"
    else:
        result = plan(problem, args.planner)
        names, actions, success_p = result.plan, result.actions, result.success_probability
        operators = [next(op for op in problem.operators if op.name == n) for n in names]
        payload.update(
            expected_reward=result.expected_reward, planning_seconds=result.seconds, **result.extra
        )
    payload.update(
        plan=names,
        plan_length=len(names),
        success_probability=success_p,
        predicted_success=success_p,
        success_rate=None,
        trials=None,
    )
    if args.save_plan is not None:
        write_plan_file(args.save_plan, problem, actions)
    console.print(
        f"[bold]{payload['planner']}[/]: {len(names)} options, model success probability {success_p:.3f}"
    )
    if args.execute:
        domain, abstract = _execution_glue(directory, meta, model)
        open_loop = args.open_loop or args.plan is not None
        controller = (
            OpenLoopController(operators) if open_loop else make_controller(problem, args.planner)
        )
        goal_test, test_name = None, "domain goal"
        if str(meta.get("goal_source", "")).startswith("given"):
            # a user-chosen goal has no simulator test: judge it by the learned symbols
            goal_test, test_name = (lambda s: problem.goal <= abstract(s)), "goal symbols hold"
        report = execute.evaluate(
            domain, controller, abstract, args.trials, args.seed, args.max_options, goal_test
        )
        predicted = predicted_success(
            problem, [e.start for e in report.episodes], args.planner,
            plan=operators if open_loop else None,
        )
        payload.update(
            report.to_dict(), closed_loop=not open_loop, seed=args.seed, goal_test=test_name,
            predicted_success=predicted,
        )
        console.print(
            f"executed {args.trials} episodes: success rate {report.success_rate:.2%}"
            f" (the model predicted {predicted:.2%} from the observed starts)"
        )
    if args.plot is not None:
        from kinesym.plots.planning import plot_plan_graph

        plot_plan_graph(
            problem, args.plot, planner=args.planner, plan=operators if args.plan else None
        )
        payload["plot"] = str(args.plot)
    if args.json:
        emit_json(payload)
    else:
        print(" ".join(names) if names else "(empty plan: the start state satisfies the goal)")
    return 0
