"""Every file a command reads may be /dev/zero, a FIFO, a symlink to a FIFO, a directory or a
sparse file of gigabytes: each is refused in one line (exit 2) before it is read, in at most
10 s and 500 MB of RSS, and nothing is written.

Each command runs its five hostile inputs in one child process (one interpreter start); the
child's stderr is captured at the descriptor, its peak RSS measured by ``os.wait4``.
"""

from __future__ import annotations

import json
import os
import shutil

import cv2
import numpy as np
import pytest
from hardening_child import MAX_RSS_MB, MAX_SECONDS, MAX_WALL_SECONDS, MEASURED, run_cases
from hardening_mutations import TALLY
from test_ownership import tree
from test_skill_files import library_dir  # noqa: F401  (fixture)

#: Sparse files this large are larger than every read limit (the largest is 4 GiB).
SPARSE_BYTES = 5 << 30
VARIANTS = ("dev-zero", "fifo", "link-to-fifo", "directory", "sparse")


def hostile(path, variant):
    """Make ``path`` (which must not exist) the hostile ``variant``."""
    if variant == "dev-zero":
        os.symlink("/dev/zero", path)
    elif variant == "fifo":
        os.mkfifo(path)
    elif variant == "link-to-fifo":
        fifo = path.with_name(f".{path.name}.fifo")
        os.mkfifo(fifo)
        os.symlink(fifo, path)
    elif variant == "directory":
        path.mkdir()
    else:
        with open(path, "wb") as fh:
            fh.truncate(SPARSE_BYTES)


@pytest.fixture(scope="module")
def good(valid_files, library_dir, tmp_path_factory):  # noqa: F811
    """Valid inputs of every reader (the hostile file replaces one of them per case)."""
    root, made, _ = valid_files
    d = tmp_path_factory.mktemp("good")
    for name in ("demos.npz", "promp.npz", "data.npz", "plan.txt", "contour.csv", "mask.png"):
        shutil.copy(root / name, d / name)
    shutil.copytree(made["model_dir"], d / "model")
    shutil.copytree(library_dir, d / "lib")
    (d / "rec.csv").write_text("t,q1\n" + "\n".join(f"{i / 10},{i / 100}" for i in range(20)) + "\n")
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[16:32, 24:40] = (0, 200, 0)  # green square (BGR)
    cv2.imwrite(str(d / "rgb.png"), rgb)
    cv2.imwrite(str(d / "depth.png"), np.full((48, 64), 800, np.uint16))
    (d / "info.yaml").write_text("width: 64\nheight: 48\nK: [60, 0, 32, 0, 60, 24, 0, 0, 1]\n")
    (d / "T.json").write_text(json.dumps(np.eye(4).tolist()))
    return d


#: Command line reading the hostile file ``h`` (others from ``g``); ``o`` is a scratch output directory.
READERS = {
    "promp fit DEMOS": (".npz", lambda g, h, o: ["promp", "fit", h, "--out", o / "m.npz"]),
    "promp condition MODEL": (".npz", lambda g, h, o: ["promp", "condition", h, "--dims", "0", "--values", "0",
                                                       "--out", o / "t.csv"]),
    "promp condition --demos": (".npz", lambda g, h, o: ["promp", "condition", g / "promp.npz", "--dims", "0",
                                                         "--values", "0", "--out", o / "t.csv", "--plot",
                                                         o / "f.png", "--demos", h]),
    "symbols learn --data": (".npz", lambda g, h, o: ["symbols", "learn", "--domain", "treasure", "--data", h,
                                                      "--out", o / "m"]),
    "plan DIR/model.npz": ("model.npz", lambda g, h, o: ["plan", h.parent]),
    "plan DIR/problem.json": ("problem.json", lambda g, h, o: ["plan", h.parent]),
    "plan --plan": (".txt", lambda g, h, o: ["plan", g / "model", "--plan", h]),
    "grasp CSV": (".csv", lambda g, h, o: ["grasp", h]),
    "grasp mask": (".png", lambda g, h, o: ["grasp", h]),
    "demos import CSV": (".csv", lambda g, h, o: ["demos", "import", h, "--out", o / "d.npz"]),
    "demos import bag": (".bag", lambda g, h, o: ["demos", "import", h, "--out", o / "d.npz"]),
    "demos import mcap": (".mcap", lambda g, h, o: ["demos", "import", h, "--out", o / "d.npz"]),
    "perceive rgb": (".png", lambda g, h, o: ["perceive", h, g / "depth.png", "--intrinsics", "60,60,32,24"]),
    "perceive depth png": (".png", lambda g, h, o: ["perceive", g / "rgb.png", h, "--intrinsics", "60,60,32,24"]),
    "perceive depth npy": (".npy", lambda g, h, o: ["perceive", g / "rgb.png", h, "--intrinsics", "60,60,32,24"]),
    "perceive --camera-info": (".yaml", lambda g, h, o: ["perceive", g / "rgb.png", g / "depth.png",
                                                         "--camera-info", h]),
    "perceive --T-world-camera json": (".json", lambda g, h, o: ["perceive", g / "rgb.png", g / "depth.png",
                                                                 "--intrinsics", "60,60,32,24",
                                                                 "--T-world-camera", h]),
    "perceive --T-world-camera csv": (".csv", lambda g, h, o: ["perceive", g / "rgb.png", g / "depth.png",
                                                               "--intrinsics", "60,60,32,24",
                                                               "--T-world-camera", h]),
    "perceive --model": (".ply", lambda g, h, o: ["perceive", g / "rgb.png", g / "depth.png", "--intrinsics",
                                                  "60,60,32,24", "--model", h]),
    "collab --skills DIR/skills.json": ("skills.json", lambda g, h, o: ["collab", "--skills", h.parent,
                                                                        "--out", o / "c"]),
    "collab --skills DIR/pick.npz": ("pick.npz", lambda g, h, o: ["collab", "--skills", h.parent, "--out", o / "c"]),
    "collab --data": (".npz", lambda g, h, o: ["collab", "--skills", g / "lib", "--data", h, "--out", o / "c"]),
}
#: Commands that run in one child (similar imports).
GROUPS = {
    "promp": [k for k in READERS if k.startswith("promp")],
    "symbols-plan": [k for k in READERS if k.startswith(("symbols", "plan"))],
    "grasp-import": [k for k in READERS if k.startswith(("grasp", "demos"))],
    "perceive": [k for k in READERS if k.startswith("perceive")],
    "collab": [k for k in READERS if k.startswith("collab")],
}


def _case_input(good, work, what, variant):
    """The hostile file for ``what`` under ``work``: a fresh copy of a directory input when it lives in one."""
    suffix, _ = READERS[what]
    if suffix in ("model.npz", "problem.json"):
        d = work / f"model-{suffix[:-5]}-{variant}"
        shutil.copytree(good / "model", d)
        target = d / suffix
    elif suffix in ("skills.json", "pick.npz"):
        d = work / f"lib-{suffix[:-4]}-{variant}"
        shutil.copytree(good / "lib", d)
        target = d / suffix
    else:
        slug = "".join(c if c.isalnum() else "_" for c in what)
        target = work / f"{slug}-{variant}{suffix}"
    if target.exists():
        target.unlink()
    hostile(target, variant)
    return target


@pytest.mark.parametrize("group", sorted(GROUPS))
def test_hostile_input_files_are_refused_before_reading(group, good, tmp_path):
    work, out = tmp_path / "work", tmp_path / "out"
    work.mkdir()
    out.mkdir()
    cases, labels = [], []
    for what in GROUPS[group]:
        for variant in VARIANTS:
            h = _case_input(good, work, what, variant)
            cases.append(READERS[what][1](good, h, out))
            labels.append(f"{what}:{variant}")
    before_good = tree(good)
    results, rss = run_cases(cases, tmp_path, timeout=60.0 + 5 * len(cases))
    failures = []
    for label, r in zip(labels, results, strict=True):
        ok = r.code == 2 and len(r.err) == 1 and r.err[0].startswith("kinesym") and "Traceback" not in r.err[0]
        ok = ok and r.cpu_seconds <= MAX_SECONDS and r.seconds <= MAX_WALL_SECONDS and rss <= MAX_RSS_MB
        MEASURED.append((f"read:{label}", rss, r.cpu_seconds))
        TALLY.append(("bounded-read", label, ok))
        if not ok:
            failures.append(f"{label}: exit {r.code} in {r.cpu_seconds:.1f} s CPU ({r.seconds:.1f} s wall), "
                            f"{rss:.0f} MB, stderr {r.err[:3]}")
    assert list(out.iterdir()) == [], sorted(p.name for p in out.iterdir())  # nothing written
    assert tree(good) == before_good
    assert not failures, "\n".join(failures)
