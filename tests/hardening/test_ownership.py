"""Outputs never cost the user a file: kinesym writes a directory only while it holds nothing
but kinesym's files (``--force`` to write anyway, keeping the user's), never writes over an input,
writes through a symlink (never replaces it), and leaves nothing of a run that failed or was
stopped (Ctrl-C, SIGTERM) — no partial output, no temporary, at any moment."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time

import pytest
from hardening_child import KINESYM, MEASURED, run, signal_when
from hardening_mutations import TALLY
from test_hostile_cli import run_cli
from test_skill_files import library_dir  # noqa: F401  (fixture)

import kinesym.atomic
from kinesym.io import DIR_MARKER, atomic_directory, output_directory, save_json


def tree(root) -> dict[str, str]:
    """Every entry under ``root`` (links not followed) -> a digest of what it is."""
    out = {}
    for dirpath, dirs, files in os.walk(root):
        for name in dirs + files:
            p = os.path.join(dirpath, name)
            rel = os.path.relpath(p, root)
            if os.path.islink(p):
                out[rel] = "link:" + os.readlink(p)
            elif os.path.isdir(p):
                out[rel] = "dir"
            else:
                with open(p, "rb") as fh:
                    out[rel] = hashlib.sha256(fh.read()).hexdigest()
    return out


# --- every command with --out -------------------------------------------------------------------
DIR_COMMANDS = {
    "demo": lambda r, out: ["demo", "--out", out, "--demos", "3", "--trials", "1"],
    "handover": lambda r, out: ["handover", "--out", out, "--demos", "3", "--trials", "1"],
    "collab": lambda r, out: ["collab", "--out", out, "--samples", "20", "--episodes", "1"],
    "symbols learn": lambda r, out: ["symbols", "learn", "--domain", "treasure", "--data", r / "data.npz",
                                     "--out", out],
}
FILE_COMMANDS = {  # outputs with a kinesym header: an existing foreign file of that name is kept
    "demos import": lambda r, out: ["demos", "import", r / "rec.csv", "--out", out],
    "promp fit": lambda r, out: ["promp", "fit", r / "demos.npz", "--out", out, "--n-basis", "5"],
    "symbols collect": lambda r, out: ["symbols", "collect", "--domain", "treasure", "--samples", "30",
                                       "--out", out],
}
#: Commands and the input their --out may not be.
INPUT_COMMANDS = {
    "demos import": lambda r: ["demos", "import", r / "rec.csv", "--out", r / "rec.csv"],
    "promp fit": lambda r: ["promp", "fit", r / "demos.npz", "--out", r / "demos.npz"],
    "promp condition": lambda r: ["promp", "condition", r / "promp.npz", "--dims", "0", "--values", "0",
                                  "--out", r / "promp.npz"],
    "promp condition --plot": lambda r: ["promp", "condition", r / "promp.npz", "--dims", "0", "--values", "0",
                                         "--out", r / "o.csv", "--plot", r / "fig.png", "--demos", r / "fig.png"],
    "symbols learn": lambda r: ["symbols", "learn", "--domain", "treasure", "--data", r / "data.npz",
                                "--out", r / "data.npz"],
    "symbols learn (input inside)": lambda r: ["symbols", "learn", "--domain", "treasure", "--data",
                                               r / "model" / "model.npz", "--out", r / "model"],
    "collab --skills": lambda r: ["collab", "--skills", r / "lib", "--out", r / "lib"],
    "collab (input inside)": lambda r: ["collab", "--skills", r / "lib", "--out", r],
    "plan --save-plan": lambda r: ["plan", r / "model", "--save-plan", r / "model" / "problem.json"],
    "demos import via a link": lambda r: ["demos", "import", r / "rec.csv", "--out", r / "rec-link.csv"],
}


@pytest.fixture()
def inputs(valid_files, library_dir, tmp_path):  # noqa: F811
    """A scratch copy of the valid inputs (the test may damage nothing outside it)."""
    root, made, _ = valid_files
    r = tmp_path / "in"
    r.mkdir()
    for name in ("demos.npz", "promp.npz", "data.npz"):
        shutil.copy(root / name, r / name)
    shutil.copytree(made["model_dir"], r / "model")
    shutil.copytree(library_dir, r / "lib")
    (r / "rec.csv").write_text("t,q1,q2\n" + "\n".join(f"{i / 10},{i / 100},{-i / 100}" for i in range(30)) + "\n")
    (r / "fig.png").write_bytes(b"\x89PNG user figure")
    os.symlink(r / "rec.csv", r / "rec-link.csv")
    return r


def _refused(what, case, argv, watched):
    before = tree(watched)
    code, err = run_cli(argv)
    ok = code == 2 and len(err) == 1 and tree(watched) == before
    TALLY.append(("ownership", f"{what}:{case}", ok))
    return ok, f"{what}: exit {code}, {err[:2]}"


@pytest.mark.parametrize("what", sorted(DIR_COMMANDS))
def test_a_directory_with_the_users_files_is_refused(what, inputs, tmp_path):
    failures = []
    user = tmp_path / "mine"
    (user / "plots").mkdir(parents=True)
    (user / "plots" / "my_figure.png").write_bytes(b"mine")
    (user / "index.html").write_text("<p>my page</p>")
    (user / "report.json").write_text('{"mine": true}')
    owned = tmp_path / "owned"  # written by kinesym, then the user added NOTES.md
    with output_directory(owned) as d:
        save_json(d / "report.json", "demo-report", {"x": 1})
    (owned / "NOTES.md").write_text("my notes")
    link = tmp_path / "link"
    os.symlink(user, link)
    for case, out in (("user-files", user), ("user-added-notes", owned), ("symlink-to-user-dir", link)):
        ok, msg = _refused(what, case, DIR_COMMANDS[what](inputs, out), tmp_path)
        if not ok:
            failures.append(f"{case}: {msg}")
    assert os.path.islink(link)
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("what", sorted(FILE_COMMANDS))
def test_a_file_kinesym_did_not_write_is_not_replaced(what, inputs, tmp_path):
    failures = []
    user = tmp_path / "mine.npz"
    user.write_bytes(b"PK\x03\x04 the user's own archive")
    link = tmp_path / "link.npz"
    os.symlink(user, link)
    for case, out in (("user-file", user), ("symlink-to-user-file", link)):
        ok, msg = _refused(what, case, FILE_COMMANDS[what](inputs, out), tmp_path)
        if not ok:
            failures.append(f"{case}: {msg}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("what", sorted(INPUT_COMMANDS))
def test_an_output_that_is_an_input_is_refused(what, inputs):
    ok, msg = _refused(what, "equals-input", INPUT_COMMANDS[what](inputs), inputs)
    assert ok, msg


def test_force_writes_next_to_the_users_files_and_keeps_them(inputs, tmp_path):
    out = tmp_path / "m"
    assert run_cli(DIR_COMMANDS["symbols learn"](inputs, out))[0] == 0
    (out / "NOTES.md").write_text("my notes")
    (out / "plots").mkdir()
    (out / "plots" / "mine.png").write_bytes(b"mine")
    assert run_cli(DIR_COMMANDS["symbols learn"](inputs, out))[0] == 2
    code, err = run_cli([*DIR_COMMANDS["symbols learn"](inputs, out), "--plot", "--force"])
    assert code == 0, err
    assert (out / "NOTES.md").read_text() == "my notes" and (out / "plots" / "mine.png").read_bytes() == b"mine"
    assert (out / "model.npz").is_file() and any(p.name != "mine.png" for p in (out / "plots").iterdir())
    assert run_cli(DIR_COMMANDS["symbols learn"](inputs, out))[0] == 2  # still the user's files in it
    user = tmp_path / "mine.npz"
    user.write_bytes(b"not kinesym's")
    assert run_cli([*FILE_COMMANDS["promp fit"](inputs, user), "--force"])[0] == 0


def test_a_symlinked_output_is_written_through_and_stays_a_link(inputs, tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    os.symlink(real, link)
    for _ in range(2):  # the second run rewrites the kinesym-written target
        code, err = run_cli(DIR_COMMANDS["symbols learn"](inputs, link))
        assert code == 0, err
        assert os.path.islink(link) and (real / "model.npz").is_file() and (real / DIR_MARKER).is_file()
    target = tmp_path / "model.npz"
    assert run_cli(FILE_COMMANDS["promp fit"](inputs, target))[0] == 0
    flink = tmp_path / "flink.npz"
    os.symlink(target, flink)
    old = target.read_bytes()
    assert run_cli([*FILE_COMMANDS["promp fit"](inputs, flink)[:-1], "7"])[0] == 0
    assert os.path.islink(flink) and target.read_bytes() != old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flink.npz", "in", "link", "model.npz", "real"]
    TALLY.append(("ownership", "symlink-followed", True))


def test_a_collab_run_that_fails_leaves_nothing_in_out(inputs, tmp_path):
    """The run stops after the skills were loaded and the domain built (the data set is of another
    domain): --out is absent afterwards, or exactly what it held before."""
    argv = ["collab", "--skills", inputs / "lib", "--data", inputs / "data.npz", "--episodes", "1"]
    fresh = tmp_path / "fresh"
    code, err = run_cli([*argv, "--out", fresh])
    ok = code == 2 and len(err) == 1 and not fresh.exists()
    old = tmp_path / "old"
    with output_directory(old) as d:
        save_json(d / "report.json", "collab-report", {"old": True})
        (d / "model").mkdir()
        (d / "model" / "x.txt").write_text("old model")
    before = tree(old)
    code2, err2 = run_cli([*argv, "--out", old])
    ok = ok and code2 == 2 and len(err2) == 1 and tree(old) == before
    ok = ok and sorted(p.name for p in tmp_path.iterdir()) == ["in", "old"]  # no temporary left
    TALLY.append(("ownership", "collab-fails-midway", ok))
    assert ok, (code, err, code2, err2, sorted(p.name for p in tmp_path.iterdir()))


@pytest.mark.skipif(not KINESYM.exists(), reason="console script not installed")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_demo_stopped_after_its_first_file_leaves_the_old_directory(signum, tmp_path):
    """Ctrl-C or SIGTERM once ``demos.npz`` is written: exit 130 / 143 with one line, and --out is
    what it was before (here: an earlier kinesym output), with no temporary beside it."""
    out = tmp_path / "D"
    with output_directory(out) as d:
        save_json(d / "report.json", "demo-report", {"earlier": True})
    before = tree(out)
    argv = ["demo", "--out", out, "--demos", "4", "--trials", "2", "--width", "160", "--height", "120"]
    child = signal_when(argv, tmp_path, lambda: (out / "demos.npz").exists(), signum)
    want = (143, "terminated") if signum == signal.SIGTERM else (130, "interrupted")
    ok = child.code == want[0] and len(child.err) == 1 and child.err[0].endswith(want[1])
    ok = ok and tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["D"]
    TALLY.append(("ownership", f"demo-{signal.Signals(signum).name}", ok))
    assert ok, (child.code, child.err[-3:], sorted(p.name for p in tmp_path.iterdir()))


# --- no temporary at any moment --------------------------------------------------------------------
@pytest.fixture(scope="module")
def learned(valid_files, tmp_path_factory):
    root, _, _ = valid_files
    out = tmp_path_factory.mktemp("learned") / "model"
    assert run_cli(DIR_COMMANDS["symbols learn"](root, out))[0] == 0
    return out


@pytest.mark.parametrize("moment", ["file-created-1", "file-created-2", "file-created-4", "dir-created",
                                    "dir-swapped"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_at_the_moment_a_temporary_is_made_leaves_none(moment, signum, inputs, learned, tmp_path,
                                                                monkeypatch):
    """The signal lands right after ``mkstemp``/``mkdtemp`` return, or right after the swap: the
    command stops with one line and nothing but the old model directory is left."""
    from hardening_child import sigterm_handler_for_tests

    out = tmp_path / "model"
    shutil.copytree(learned, out, symlinks=True)
    before = tree(out)
    name = "mkstemp" if moment.startswith("file") else "mkdtemp"
    at = int(moment.rsplit("-", 1)[1]) if moment.startswith("file") else 1  # which temporary: the probe, ...
    real = getattr(tempfile, name)
    hit = {"n": 0}

    def and_signal(*a, **k):
        result = real(*a, **k)
        hit["n"] += 1
        if moment != "dir-swapped" and hit["n"] == at:
            os.kill(os.getpid(), signum)
        return result

    monkeypatch.setattr(kinesym.atomic.tempfile, name, and_signal)
    if moment == "dir-swapped":
        exchange = kinesym.atomic._exchange

        def swap_then_signal(a, b):
            done = exchange(a, b)
            os.kill(os.getpid(), signum)
            return done
        monkeypatch.setattr(kinesym.atomic, "_exchange", swap_then_signal)
    old_handler = sigterm_handler_for_tests()
    try:
        code, err = run_cli(DIR_COMMANDS["symbols learn"](inputs, out))
    finally:
        signal.signal(signal.SIGTERM, old_handler)
    want = 143 if signum == signal.SIGTERM else 130
    left = sorted(p.name for p in tmp_path.iterdir())
    state = tree(out)
    ok = hit["n"] >= at and code == want and len(err) == 1 and left == ["in", "model"]
    ok = ok and (state == before or moment == "dir-swapped")  # after the swap: the new model, complete
    if moment == "dir-swapped":
        ok = ok and json.loads((out / DIR_MARKER).read_text())["entries"] == sorted(
            str(p.relative_to(out)) for p in out.rglob("*") if p.name != DIR_MARKER)
    TALLY.append(("ownership", f"signal-{moment}-{signal.Signals(signum).name}", ok))
    assert ok, (moment, code, err, left)


def test_atomic_directory_refuses_a_kinesym_directory_the_user_added_to(tmp_path):
    target = tmp_path / "model"
    with atomic_directory(target) as tmp:
        (tmp / "model.npz").write_text("1")
    (target / "NOTES.md").write_text("mine")
    with pytest.raises(Exception, match="NOTES.md"), atomic_directory(target) as tmp:
        (tmp / "model.npz").write_text("2")
    assert (target / "NOTES.md").read_text() == "mine" and (target / "model.npz").read_text() == "1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model"]


@pytest.mark.skipif(not KINESYM.exists(), reason="console script not installed")
def test_closed_stdout_is_one_line(tmp_path):
    done = subprocess.run(f"'{KINESYM}' info >&-", shell=True, cwd=tmp_path, capture_output=True, timeout=120)
    err = [line for line in done.stderr.decode(errors="replace").splitlines() if line.strip()]
    ok = done.returncode == 2 and len(err) == 1 and "standard output is closed" in err[0]
    TALLY.append(("ownership", "stdout-closed", ok))
    assert ok, (done.returncode, err[-3:])


@pytest.mark.skipif(not KINESYM.exists(), reason="console script not installed")
def test_sigterm_during_collection_is_one_line_and_leaves_nothing(tmp_path):
    out = tmp_path / "data.npz"
    t0 = time.monotonic()
    child = signal_when(["symbols", "collect", "--domain", "playroom", "--samples", "400000", "--out", out],
                        tmp_path, lambda: time.monotonic() - t0 > 2.5, signal.SIGTERM)
    ok = child.code == 143 and child.err in (["kinesym: terminated"], ["kinesym symbols: terminated"])
    ok = ok and list(tmp_path.iterdir()) == []
    MEASURED.append(("sigterm-collect", child.rss_mb, child.seconds))
    TALLY.append(("ownership", "sigterm-collect", ok))
    assert ok, (child.code, child.err[-3:])
    assert run(["info"], tmp_path).code == 0


def test_an_earlier_versions_output_is_rewritten_but_not_a_lookalike(tmp_path):
    """No manifest (written before manifests existed): rewritable only if it holds nothing but the
    command's own names and a kinesym-tagged file among them."""
    from kinesym.errors import OutputError
    from kinesym.ownership import check_owned

    owned = ("report.json", "demos.npz", "index.html")
    old = tmp_path / "old"
    old.mkdir()
    save_json(old / "report.json", "demo-report", {"x": 1})
    (old / "index.html").write_text("<p>kinesym</p>")
    assert check_owned(old, owned=owned) == []
    (old / "NOTES.md").write_text("mine")
    with pytest.raises(OutputError, match="NOTES.md"):
        check_owned(old, owned=owned)
    lookalike = tmp_path / "lookalike"
    lookalike.mkdir()
    (lookalike / "report.json").write_text('{"mine": true}')
    (lookalike / "index.html").write_text("<p>my page</p>")
    with pytest.raises(OutputError, match="index.html"):
        check_owned(lookalike, owned=owned)
    TALLY.append(("ownership", "earlier-version-output", True))
