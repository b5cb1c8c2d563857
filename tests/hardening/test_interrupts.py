"""Ctrl-C at any moment (start-up, imports, collection, learning, writing): exit 130, one line,
no partial output, and a model directory that is the old one or the new one.

Real SIGINTs are sent to the ``kinesym`` console script at several delays; the moments
inside a model directory's write are hit exactly by raising KeyboardInterrupt in-process
after each file.
"""

from __future__ import annotations

import hashlib
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hardening_mutations import TALLY
from test_hostile_cli import run_cli

import kinesym.atomic

KINESYM = Path(sys.executable).with_name("kinesym")


def interrupt(argv, delay, cwd):
    """Run ``kinesym argv``, send SIGINT after ``delay`` s; returns (exit code, stderr lines, stdout)."""
    p = subprocess.Popen([str(KINESYM), *map(str, argv)], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    return p.returncode, [line for line in err.decode(errors="replace").splitlines() if line.strip()], out


def digest(directory: Path) -> dict[str, str]:
    return {str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob("*")) if p.is_file()}


@pytest.mark.skipif(not KINESYM.exists(), reason="console script not installed")
def test_ctrl_c_during_start_up_imports_and_collection(tmp_path):
    out = tmp_path / "data.npz"
    for delay in (0.8, 1.5, 3.0):  # after the interpreter's own start-up (site, .pth files: ~40 ms idle)
        code, err, stdout = interrupt(["symbols", "collect", "--domain", "playroom", "--samples", "400000",
                                       "--out", out], delay, tmp_path)
        ok = code == 130 and len(err) == 1 and err[0].endswith("interrupted") and not stdout
        ok = ok and not out.exists() and list(tmp_path.iterdir()) == []  # no partial file, no temporary
        TALLY.append(("interrupt", f"collect@{delay}s", ok))
        assert ok, (delay, code, err[:5])


def _learn(root, target, seed):
    return ["symbols", "learn", "--domain", "treasure", "--data", root / "data.npz", "--out", target,
            "--seed", str(seed)]


@pytest.fixture(scope="module")
def old_model(valid_files, tmp_path_factory):
    root, _, _ = valid_files
    target = tmp_path_factory.mktemp("old") / "model"
    assert run_cli(_learn(root, target, 1))[0] == 0
    return target


@pytest.mark.parametrize("after", [1, 3])
def test_interrupt_after_any_file_of_a_model_directory_keeps_the_old_one(after, valid_files, old_model, tmp_path,
                                                                         monkeypatch):
    root, _, _ = valid_files
    target = tmp_path / "model"
    shutil.copytree(old_model, target)
    old = digest(target)
    real = kinesym.atomic.atomic_path
    count = {"n": 0}

    def counting(path):
        count["n"] += 1
        if count["n"] > after:
            raise KeyboardInterrupt
        return real(path)

    monkeypatch.setattr(kinesym.atomic, "atomic_path", counting)
    code, err = run_cli(_learn(root, target, 2))
    ok = count["n"] > after and code == 130 and len(err) == 1 and err[0].endswith("interrupted")
    ok = ok and digest(target) == old and sorted(p.name for p in tmp_path.iterdir()) == ["model"]
    TALLY.append(("interrupt", f"learn-after-file-{after}", ok))
    assert ok, (code, err, sorted(p.name for p in tmp_path.iterdir()))


@pytest.mark.skipif(not KINESYM.exists(), reason="console script not installed")
def test_sigint_while_learning_leaves_old_or_new_never_a_mix(valid_files, tmp_path):
    root, _, _ = valid_files
    target = tmp_path / "model"
    assert run_cli(_learn(root, target, 2))[0] == 0  # the new model, for comparison
    new = digest(target)
    assert run_cli(_learn(root, target, 1))[0] == 0
    old = digest(target)
    for delay in (3.0,):
        code, err, _ = interrupt(_learn(root, target, 2), delay, tmp_path)
        state = digest(target)
        ok = state in (old, new) and sorted(p.name for p in tmp_path.iterdir()) == ["model"]
        ok = ok and (code == 130 and err[-1].endswith("interrupted") and "Traceback" not in str(err)
                     or code == 0 and state == new)
        TALLY.append(("interrupt", f"learn@{delay}s", ok))
        assert ok, (delay, code, err[-3:])
        if state == new:
            assert run_cli(_learn(root, target, 1))[0] == 0


def test_ctrl_c_after_the_command_finished_changes_nothing(tmp_path):
    """A SIGINT that lands after ``main`` returned (output complete, interpreter shutting down) is ignored:
    the exit code stays the command's, not a death by signal (-2) from a thread the signal reached."""
    script = ("import os, signal, sys, time\n"
              "sys.argv[0] = 'kinesym'\n"
              "from kinesym.cli import main\n"
              "code = main(['info'])\n"
              "os.kill(os.getpid(), signal.SIGINT)\n"
              "time.sleep(0.2)\n"
              "sys.exit(code)\n")
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, timeout=120)
    assert done.returncode == 0, done.stderr.decode(errors="replace")[-300:]
    assert b"interrupted" not in done.stderr
