"""The console script: version, help, and JSON from ``info``."""

from __future__ import annotations

import json
import subprocess
import sys

from kinesym import __version__
from kinesym.cli import main


def test_version_flag_prints_the_package_version(capsys):
    try:
        main(["--version"])
    except SystemExit as exc:
        assert exc.code == 0
    assert __version__ in capsys.readouterr().out


def test_info_prints_one_json_line(capsys):
    assert main(["info"]) == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["kinesym"] == __version__
    assert payload["libraries"]["numpy"]


def test_console_script_runs_as_a_module():
    out = subprocess.run([sys.executable, "-m", "kinesym.cli", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    assert "usage: kinesym" in out.stdout


def test_usage_errors_are_one_line_with_exit_code_2(capsys):
    for argv in (["nosuch"], ["promp", "fit"], ["grasp", "x.csv", "--order", "abc"]):
        try:
            main(argv)
        except SystemExit as exc:
            assert exc.code == 2
        else:  # pragma: no cover - argparse always exits on usage errors
            raise AssertionError(f"{argv} did not exit")
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error:" in err[0]
