"""Numeric list flags take space- and comma-separated numbers, negative ones included."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.cli import build_parser, main
from kinesym.promp import ProMP


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    rng = np.random.default_rng(0)
    z = np.linspace(0.0, 1.0, 30)
    demos = [np.column_stack([a + np.sin(3 * z), b + z]) for a, b in rng.normal(0, 0.2, (6, 2))]
    path = tmp_path_factory.mktemp("numbers") / "m.npz"
    ProMP(5, dim_names=["x", "y"]).fit(demos).save(path)
    return path


def _condition(model_path, *flags: str) -> list[str]:
    return ["promp", "condition", str(model_path), "--dims", "x", "y", "--out", "unused.csv", *flags]


#: Every numeric list flag of the CLI, with a value list that has a negative number.
NUMBER_LISTS = [("--values", ["-0.19", "0.0"], [-0.19, 0.0]),
                ("--phases", ["0", "1e-1", "-.5"], [0.0, 0.1, -0.5])]


@pytest.mark.parametrize(("flag", "tokens", "expected"), NUMBER_LISTS)
def test_both_spellings_parse_to_the_same_numbers(model_path, flag: str, tokens: list[str], expected: list[float]) -> None:
    other = [("--values", ["1"]), ("--phases", ["0"])]
    rest = [x for f, v in other if f != flag for x in (f, *v)]
    spaced = build_parser().parse_args(_condition(model_path, flag, *tokens, *rest))
    joined = build_parser().parse_args(_condition(model_path, f"{flag}={','.join(tokens)}", *rest))
    mixed = build_parser().parse_args(_condition(model_path, flag, ",".join(tokens[:2]), *tokens[2:], *rest))
    dest = flag.lstrip("-")
    assert getattr(spaced, dest) == getattr(joined, dest) == getattr(mixed, dest) == pytest.approx(expected)


def test_negative_values_condition_the_model(model_path, tmp_path) -> None:
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    base = ["promp", "condition", str(model_path), "--dims", "x", "y"]
    assert main([*base, "--values", "-0.19", "0.0", "--out", str(a)]) == 0
    assert main([*base, "--values=-0.19,0.0", "--out", str(b)]) == 0
    assert a.read_text() == b.read_text()
    row = np.loadtxt(a, delimiter=",", skiprows=1)[0]
    assert row[2] == pytest.approx(-0.19, abs=1e-3)


@pytest.mark.parametrize(("flags", "message"), [
    (["--values", "-0.19,abc"], "is not a number or a comma-separated list"),
    (["--values", "1,,2"], "is not a number or a comma-separated list"),
    (["--values", "1", "2", "--phases", "-0.5"], "phase"),
])
def test_bad_number_lists_are_one_line_and_exit_2(model_path, tmp_path, capsys, flags, message) -> None:
    argv = ["promp", "condition", str(model_path), "--dims", "x", "y", "--out", str(tmp_path / "o.csv"), *flags]
    try:
        code = main(argv)
    except SystemExit as exc:  # a usage error leaves through argparse
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "expected at least one argument" not in err
