"""The same hostile files through the command line: exit code 2 and exactly one stderr line.

Also the files of one model directory must agree (same domain, same writer, the problem's
symbols defined by the model), else ``kinesym plan`` refuses the directory.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil

import pytest
from hardening_mutations import TALLY

from kinesym.cli import main


def run_cli(argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, [line for line in err.getvalue().splitlines() if line.strip()]


def _argv(name, path, work, model_dir):
    """Command line that makes ``kinesym`` read ``path`` as a ``name`` file."""
    if name == "promp":
        return ["promp", "condition", path, "--dims", "0", "--values", "0.1", "--out", work / "o.csv"]
    if name == "demonstrations":
        return ["promp", "fit", path, "--out", work / "m.npz", "--n-basis", "5"]
    if name == "option-data":
        return ["symbols", "learn", "--domain", "treasure", "--data", path, "--out", work / "learned"]
    if name in ("symbolic-model", "problem"):
        d = work / "dir"
        if not d.exists():
            shutil.copytree(model_dir, d)
        shutil.copy(path, d / ("model.npz" if name == "symbolic-model" else "problem.json"))
        return ["plan", d, "--json"]
    if name == "plan":
        return ["plan", model_dir, "--plan", path]
    return ["grasp", path]


def _cli_subset(mutations, max_arrays=6):
    """Every mutation, but the per-array ones of at most ``max_arrays`` arrays (the API test has all)."""
    arrays = []
    out = []
    for m in mutations:
        head = m[0].split(":")[0]
        if ":" in m[0] and not head.startswith("meta."):
            if head not in arrays:
                arrays.append(head)
            if len(arrays) > max_arrays:
                continue
        out.append(m)
    return out


@pytest.mark.parametrize("name", ["promp", "demonstrations", "option-data", "symbolic-model", "problem",
                                  "plan", "contour-csv", "contour-mask"])
def test_hostile_files_exit_2_with_one_line(name, valid_files, tmp_path):
    _, made, loaders = valid_files
    loader = next(ld for ld in loaders if ld.name == name)
    failures = []
    for mut_name, _, make in _cli_subset(loader.mutations):
        dst = tmp_path / f"bad{loader.path.suffix}"
        make(loader.path, dst)
        code, err = run_cli(_argv(name, dst, tmp_path, made["model_dir"]))
        ok = code == 2 and len(err) == 1 and err[0].startswith("kinesym") and "Traceback" not in err[0]
        TALLY.append((f"cli:{name}", mut_name, ok))
        if not ok:
            failures.append(f"{mut_name}: exit {code}, stderr {err[:3]}")
    assert not (tmp_path / "learned").exists() and not (tmp_path / "m.npz").exists()  # no partial output
    assert not failures, "\n".join(failures)


def _edit_problem(model_dir, tmp_path, edit):
    d = tmp_path / "dir"
    shutil.copytree(model_dir, d)
    doc = json.loads((d / "problem.json").read_text())
    edit(doc)
    (d / "problem.json").write_text(json.dumps(doc))
    return d


@pytest.mark.parametrize("case", ["other-domain", "symbol-not-in-model", "other-writer", "option-not-in-model"])
def test_files_of_one_directory_must_agree(case, valid_files, tmp_path):
    _, made, _ = valid_files
    edits = {
        "other-domain": lambda d: d["meta"].update(domain="playroom"),
        "symbol-not-in-model": lambda d: d["meta"]["symbols"].update({next(iter(d["meta"]["symbols"])): "ghost_s1"}),
        "other-writer": lambda d: d.update(writer="kinesym 9.9.9"),
        "option-not-in-model": lambda d: d["problem"]["operators"][0].update(option="fly"),
    }
    directory = _edit_problem(made["model_dir"], tmp_path, edits[case])
    code, err = run_cli(["plan", directory])
    TALLY.append(("directory", case, code == 2 and len(err) == 1))
    assert code == 2 and len(err) == 1, err
    assert "problem.json" in err[0] and "model.npz" in err[0]
