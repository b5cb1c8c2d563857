"""``kinesym promp fit`` / ``condition``: files, JSON line, plots, and exit code 2 on bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.promp import ProMP, save_demonstrations


@pytest.fixture(scope="module")
def files(tmp_path_factory, demos):
    root = tmp_path_factory.mktemp("promp_cli")
    demo_path = save_demonstrations(root / "demos.npz", demos)
    return root, demo_path


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_fit_then_condition_writes_model_csv_and_plot(files, demos, capsys):
    root, demo_path = files
    model_path = root / "model.npz"
    assert main(["promp", "fit", str(demo_path), "--out", str(model_path), "--n-basis", "6"]) == 0
    fitted = _last_json(capsys)
    assert fitted["n_demos"] == len(demos) and fitted["n_dims"] == 16
    state = demos[2].object_state
    out, png = root / "traj.csv", root / "traj.png"
    argv = ["promp", "condition", str(model_path), "--dims", "0,1,2", "3", "4", "5", "6", "7", "8",
            "--values", *map(str, state), "--out", str(out), "--plot", str(png), "--demos", str(demo_path),
            "--n-steps", "50"]
    assert main(argv) == 0
    summary = _last_json(capsys)
    assert summary["dims"][0] == "obj_c_x" and summary["n_steps"] == 50
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    header = out.read_text().splitlines()[0].split(",")
    assert table.shape == (50, 2 + 2 * 16) and header[:3] == ["phase", "time_s", "obj_c_x_mean"]
    expected = ProMP.load(model_path).condition(range(9), state).mean_trajectory(np.linspace(0, 1, 50))
    np.testing.assert_allclose(table[:, 2:18], expected, rtol=1e-7, atol=1e-9)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_condition_by_names_at_several_phases_and_context_mode(files, capsys):
    root, demo_path = files
    model_path = root / "model2.npz"
    assert main(["promp", "fit", str(demo_path), "--out", str(model_path), "--n-basis", "5"]) == 0
    out = root / "t2.csv"
    argv = ["promp", "condition", str(model_path), "--dims", "q1,q2", "--values", "0.1", "-0.5", "0.2", "-0.4",
            "--phases", "0", "1", "--noise", "1e-4", "--out", str(out)]
    assert main(argv) == 0
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table[-1, 2 + 9] == pytest.approx(0.2, abs=0.02)
    assert main(["promp", "condition", str(model_path), "--dims", "0", "--values", "0.6", "--context",
                 "--out", str(out)]) == 0
    assert _last_json(capsys)["mode"] == "context"


@pytest.mark.parametrize(
    "argv",
    [
        ["promp", "condition", "{model}", "--dims", "99", "--values", "1", "--out", "{out}"],
        ["promp", "condition", "{model}", "--dims", "0", "--values", "1", "2", "--out", "{out}"],
        ["promp", "condition", "{model}", "--dims", "0", "--values", "nan", "--out", "{out}"],
        ["promp", "condition", "{model}", "--dims", "0", "--values", "1", "--noise", "0", "--out", "{out}"],
        ["promp", "condition", "{missing}", "--dims", "0", "--values", "1", "--out", "{out}"],
        ["promp", "fit", "{missing}", "--out", "{out}"],
        ["promp", "fit", "{demos}", "--out", "{out}", "--n-basis", "0"],
    ],
)
def test_bad_input_is_one_line_on_stderr_and_exit_code_2(files, capsys, argv):
    root, demo_path = files
    model_path = root / "model3.npz"
    if not model_path.exists():
        assert main(["promp", "fit", str(demo_path), "--out", str(model_path), "--n-basis", "4"]) == 0
    capsys.readouterr()
    subs = {"model": str(model_path), "out": str(root / "x.csv"), "missing": str(root / "nope.npz"),
            "demos": str(demo_path)}
    assert main([a.format(**subs) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("kinesym promp: error:")
