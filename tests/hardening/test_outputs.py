"""Outputs: unwritable places fail at once in one line; directories and files are all-or-nothing,
get the umask's mode, and identical runs write identical bytes."""

from __future__ import annotations

import os
import stat
import zipfile

import numpy as np
import pytest
from hardening_mutations import TALLY
from test_hostile_cli import run_cli

from kinesym.errors import OutputError
from kinesym.io import DIR_MARKER, atomic_directory, save_json, save_npz
from kinesym.validate import check_output


@pytest.fixture()
def places(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    ro = tmp_path / "read_only"
    ro.mkdir()
    ro.chmod(0o555)
    yield {"parent-is-a-file": blocker / "x", "read-only-dir": ro / "x", "proc": "/proc/kinesym_x",
           "dev": "/dev/kinesym_x", "missing-parent-under-a-file": blocker / "a" / "b" / "x"}
    ro.chmod(0o755)


def _commands(valid_files, tmp_path, out, suffix):
    root, made, _ = valid_files
    d = made["model_dir"]
    return {
        "promp fit --out": ["promp", "fit", root / "demos.npz", "--out", f"{out}.npz", "--n-basis", "5"],
        "promp fit --plot": ["promp", "fit", root / "demos.npz", "--out", tmp_path / "m.npz", "--plot", f"{out}{suffix}"],
        "promp condition --out": ["promp", "condition", root / "promp.npz", "--dims", "0", "--values", "0",
                                  "--out", f"{out}.csv"],
        "symbols collect --out": ["symbols", "collect", "--domain", "treasure", "--samples", "50", "--out", f"{out}.npz"],
        "symbols learn --out": ["symbols", "learn", "--domain", "treasure", "--data", root / "data.npz", "--out", out],
        "plan --save-plan": ["plan", d, "--save-plan", f"{out}.txt"],
        "plan --plot": ["plan", d, "--plot", f"{out}{suffix}"],
        "grasp --plot": ["grasp", root / "contour.csv", "--plot", f"{out}{suffix}"],
        "domains render --out": ["domains", "render", "--domain", "treasure", "--out", f"{out}{suffix}"],
    }


@pytest.mark.parametrize("place", ["parent-is-a-file", "read-only-dir", "proc", "dev", "missing-parent-under-a-file"])
def test_unwritable_outputs_exit_2_in_one_line(place, places, valid_files, tmp_path):
    failures = []
    for what, argv in _commands(valid_files, tmp_path, places[place], ".png").items():
        code, err = run_cli(argv)
        ok = code == 2 and len(err) == 1 and "cannot write" in err[0]
        TALLY.append(("output", f"{what}:{place}", ok))
        if not ok:
            failures.append(f"{what}: exit {code} {err[:2]}")
    assert not failures, "\n".join(failures)
    assert not list(tmp_path.rglob(".kinesym-probe-*"))


def test_unsupported_figure_extension_exits_2(valid_files, tmp_path):
    for what, argv in _commands(valid_files, tmp_path, tmp_path / "fig", ".xyz").items():
        if "--plot" in what or what.startswith("domains"):
            code, err = run_cli(argv)
            TALLY.append(("output", f"{what}:.xyz", code == 2))
            assert code == 2 and len(err) == 1 and "figure format" in err[0], (what, err)
            assert not (tmp_path / "fig.xyz").exists()


def test_dev_null_is_never_replaced():
    with pytest.raises(OutputError):
        check_output("/dev/null", kind="file")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_atomic_directory_replaces_whole_or_keeps_the_old(tmp_path):
    target = tmp_path / "model"
    with atomic_directory(target) as tmp:
        (tmp / "a.txt").write_text("old")
    for exc in (RuntimeError("crash"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), atomic_directory(target) as tmp:
            (tmp / "a.txt").write_text("new")
            (tmp / "b.txt").write_text("half")
            raise exc
        assert sorted(p.name for p in target.iterdir()) == [DIR_MARKER, "a.txt"]
        assert (target / "a.txt").read_text() == "old"
    with atomic_directory(target) as tmp:
        (tmp / "b.txt").write_text("new")
    assert sorted(p.name for p in target.iterdir()) == [DIR_MARKER, "b.txt"]  # replaced whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model"]  # no temporaries left


def test_atomic_directory_never_discards_files_it_did_not_write(tmp_path):
    target = tmp_path / "mine"
    target.mkdir()
    (target / "thesis.tex").write_text("precious")
    with pytest.raises(OutputError, match="thesis.tex"), atomic_directory(target) as tmp:
        (tmp / "model.npz").write_text("x")
    assert (target / "thesis.tex").read_text() == "precious"


def test_temporaries_of_a_crashed_run_are_removed(tmp_path):
    stale = tmp_path / ".model.kinesym-tmp-999999999-abc"  # a pid that cannot be running
    stale.mkdir()
    with atomic_directory(tmp_path / "model") as tmp:
        (tmp / "x").write_text("1")
    assert not stale.exists()


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077])
def test_files_and_directories_get_the_umask_mode(tmp_path, mask):
    old = os.umask(mask)
    try:
        save_npz(tmp_path / "a.npz", "thing", {"x": np.ones(3)})
        save_json(tmp_path / "a.json", "thing", {"x": 1})
        with atomic_directory(tmp_path / "d") as tmp:
            (tmp / "f").write_text("1")
    finally:
        os.umask(old)
    for f in ("a.npz", "a.json", f"d/{DIR_MARKER}"):
        assert stat.S_IMODE((tmp_path / f).stat().st_mode) == 0o666 & ~mask, f
    assert stat.S_IMODE((tmp_path / "d").stat().st_mode) == 0o777 & ~mask


def test_npz_bytes_depend_only_on_contents(tmp_path):
    arrays = {"x": np.arange(5.0), "y": np.eye(2, dtype=np.int32)}
    save_npz(tmp_path / "a.npz", "thing", arrays, {"n": 1})
    os.utime(tmp_path / "a.npz", (0, 0))
    save_npz(tmp_path / "b.npz", "thing", arrays, {"n": 1})
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    with zipfile.ZipFile(tmp_path / "a.npz") as zf:
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}


def test_identical_runs_write_identical_model_and_data_files(valid_files, tmp_path):
    root, _, _ = valid_files
    for k in (1, 2):
        assert run_cli(["symbols", "collect", "--domain", "treasure", "--samples", "150", "--seed", "5",
                        "--out", tmp_path / f"d{k}.npz"])[0] == 0
        assert run_cli(["symbols", "learn", "--domain", "treasure", "--data", root / "data.npz", "--seed", "1",
                        "--out", tmp_path / f"m{k}"])[0] == 0
        assert run_cli(["promp", "fit", root / "demos.npz", "--n-basis", "5", "--out", tmp_path / f"p{k}.npz"])[0] == 0
    assert (tmp_path / "d1.npz").read_bytes() == (tmp_path / "d2.npz").read_bytes()
    assert (tmp_path / "p1.npz").read_bytes() == (tmp_path / "p2.npz").read_bytes()
    names = sorted(p.name for p in (tmp_path / "m1").iterdir())
    assert "model.npz" in names and names == sorted(p.name for p in (tmp_path / "m2").iterdir())
    for name in names:
        assert (tmp_path / "m1" / name).read_bytes() == (tmp_path / "m2" / name).read_bytes(), name
