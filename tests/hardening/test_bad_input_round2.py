"""Bad input of the newer modules: recordings, perception files, phase estimation, domains and
mixtures. Silently accepted values become errors, raw tracebacks one-line errors, library noise
on stderr goes away (checked at the file descriptor, in a child), and sizes that drive work are
bounded before the work starts."""

from __future__ import annotations

import json
import math
import shutil

import cv2
import numpy as np
import pytest
from hardening_child import MAX_RSS_MB, MAX_SECONDS, MAX_WALL_SECONDS, MEASURED, run_cases
from hardening_mutations import TALLY
from test_bounded_reads import good  # noqa: F401  (fixture)
from test_hostile_cli import run_cli
from test_skill_files import library_dir  # noqa: F401  (fixture)

from kinesym.errors import (
    InvalidParameterError,
    KinesymError,
    PhaseEstimationError,
    RecordingError,
)
from kinesym.importers import import_bag, import_csv, import_demonstrations, write_demo_bag


def _tally(family, case, ok):
    TALLY.append((family, case, ok))
    return ok


# --- recordings ---------------------------------------------------------------------------------------
def _bag(tmp_path, fmt, positions, names=("j1", "j2")):
    t = np.linspace(0.0, 1.0, positions.shape[0])
    path = tmp_path / ("rec.bag" if fmt == "ros1" else f"rec-{fmt}")
    return write_demo_bag(path, t, list(names), positions, fmt=fmt)


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "duplicate-name"])
def test_bad_joint_values_in_a_bag_are_refused_at_import(fmt, bad, tmp_path):
    q = np.tile(np.linspace(0.0, 1.0, 12)[:, None], (1, 2))
    names = ("j1", "j2")
    if bad == "duplicate-name":
        names = ("j1", "j1")
    else:
        q[5, 1] = float(bad)
    path = _bag(tmp_path, fmt, q, names)
    with pytest.raises(RecordingError) as info:
        import_bag(path, joint_names=["j1"] if bad == "duplicate-name" else None)
    ok = ("twice" in str(info.value)) if bad == "duplicate-name" else ("non-finite" in str(info.value))
    assert _tally("bags", f"{fmt}:{bad}", ok and "j" in str(info.value)), str(info.value)
    code, err = run_cli(["demos", "import", path, "--out", tmp_path / "d.npz"])
    assert code == 2 and len(err) == 1 and not (tmp_path / "d.npz").exists(), err


def _corrupt(tmp_path, fmt):
    path = _bag(tmp_path, fmt, np.tile(np.linspace(0.0, 1.0, 40)[:, None], (1, 2)))
    if fmt == "mcap":
        path = next(path.glob("*.mcap"))
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 64] = b"\xff" * 64
    return path, bytes(data)


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
@pytest.mark.parametrize("damage", ["garbled-middle", "truncated", "garbage", "empty"])
def test_a_corrupt_bag_is_one_line(fmt, damage, tmp_path):
    path, garbled = _corrupt(tmp_path, fmt)
    whole = path.read_bytes()
    target = tmp_path / f"bad{path.suffix}"
    target.write_bytes({"garbled-middle": garbled, "truncated": whole[: len(whole) * 2 // 3],
                        "garbage": b"#ROSBAG V2.0\n" + bytes(range(256)) * 8 if fmt == "ros1"
                        else b"\x89MCAP0\r\n" + bytes(range(256)) * 8, "empty": b""}[damage])
    code, err = run_cli(["demos", "import", target, "--out", tmp_path / "d.npz"])
    ok = code == 2 and len(err) == 1 and "Traceback" not in err[0] and "internal error" not in err[0]
    assert _tally("bags", f"corrupt-{fmt}:{damage}", ok), (code, err)


@pytest.mark.parametrize("value", ["''", "a,,b", ",", "a, ,b"])
def test_empty_joint_names_are_one_line(value, tmp_path):
    path = _bag(tmp_path, "ros1", np.tile(np.linspace(0.0, 1.0, 12)[:, None], (1, 2)))
    code, err = run_cli(["demos", "import", path, "--joint-names", value.strip("'"), "--out", tmp_path / "d.npz"])
    assert _tally("cli-args", f"--joint-names {value}", code == 2 and len(err) == 1 and "joint" in err[0]), err


CSV = "t,q1,q2\n" + "\n".join(f"{i / 10},{i / 100},{-i / 100}" for i in range(20)) + "\n"
API_CALLS = {
    "csv-path-int": lambda p: import_csv(3),
    "csv-path-none": lambda p: import_csv(None),
    "csv-time-scale-str": lambda p: import_csv(p, time_scale="1e-9"),
    "csv-time-scale-nan": lambda p: import_csv(p, time_scale=float("nan")),
    "csv-time-scale-bool": lambda p: import_csv(p, time_scale=True),
    "csv-object-columns-int": lambda p: import_csv(p, object_columns=3),
    "csv-object-columns-str": lambda p: import_csv(p, object_columns="obj_*"),
    "csv-joint-columns-int": lambda p: import_csv(p, joint_columns=[1, 2]),
    "csv-time-column-int": lambda p: import_csv(p, time_column=0),
    "csv-object-series-str": lambda p: import_csv(p, object_series="yes"),
    "bag-path-int": lambda p: import_bag(3),
    "bag-path-none": lambda p: import_bag(None),
    "bag-joint-names-int": lambda p: import_bag(p, joint_names=[1, 2]),
    "bag-joint-names-str": lambda p: import_bag(p, joint_names="j1"),
    "bag-joint-names-empty": lambda p: import_bag(p, joint_names=["j1", ""]),
    "bag-joint-names-twice": lambda p: import_bag(p, joint_names=["j1", "j1"]),
    "bag-topic-int": lambda p: import_bag(p, joints_topic=5),
    "many-paths-str": lambda p: import_demonstrations(str(p)),
    "many-paths-int": lambda p: import_demonstrations([3]),
    "many-unknown-option": lambda p: import_demonstrations([p], csv_options={"time_scal": 1.0}),
    "many-options-list": lambda p: import_demonstrations([p], bag_options=[1]),
}


@pytest.mark.parametrize("case", sorted(API_CALLS))
def test_importer_arguments_of_the_wrong_type_are_invalid_parameters(case, tmp_path):
    (tmp_path / "rec.csv").write_text(CSV)
    p = tmp_path / "rec.csv" if case.startswith(("csv", "many")) else _bag(tmp_path, "ros1", np.zeros((5, 2)))
    with pytest.raises(InvalidParameterError):
        API_CALLS[case](p)
    _tally("api-args", case, True)


@pytest.mark.parametrize("case", ["field-over-limit", "time-scale-overflow", "nul-byte"])
def test_csv_readers_choke_in_one_line(case, tmp_path):
    path = tmp_path / "rec.csv"
    if case == "field-over-limit":
        path.write_text("t,q1\n0," + "1" * 140_000 + "\n1,2\n2,3\n")
        argv = []
    elif case == "time-scale-overflow":
        path.write_text("t,q1\n0,1\n1e300,2\n2e300,3\n")
        argv = ["--time-scale", "1e300"]
    else:
        path.write_bytes(b"t,q1\n0,1\n1,\x002\n2,3\n")
        argv = []
    code, err = run_cli(["demos", "import", path, "--out", tmp_path / "d.npz", *argv])
    ok = code == 2 and len(err) == 1 and "Warning" not in err[0] and str(path) in err[0]
    assert _tally("csv", case, ok), err


# --- perception ------------------------------------------------------------------------------------------
def _perceive(good, *extra):  # noqa: F811
    return ["perceive", good / "rgb.png", good / "depth.png", *extra]


PERCEPTION = {
    "K-as-strings": ("info.yaml", "width: 64\nheight: 48\nK: ['60', '0', '32', '0', '60', '24', '0', '0', '1']\n",
                     "K"),
    "K-as-json-strings": ("info.json", json.dumps({"width": 64, "height": 48, "K": [str(v) for v in
                                                  [60, 0, 32, 0, 60, 24, 0, 0, 1]]}), "K"),
    "K-as-booleans": ("info.json", json.dumps({"width": 64, "height": 48,
                                               "K": [True, False, True, False, True, True, False, False, True]}),
                      "K"),
    "width-infinite": ("info.yaml", "width: .inf\nheight: 48\nK: [60, 0, 32, 0, 60, 24, 0, 0, 1]\n", "width"),
    "billion-laughs": ("info.yaml", "a: &a ['lol','lol','lol','lol','lol','lol','lol','lol','lol']\n"
                       + "".join(f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},"
                                 f"*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},"
                                 f"*{chr(97 + i)}]\n" for i in range(9))
                       + "K: *j\nwidth: 64\nheight: 48\n", "alias"),
    "T-booleans": ("T.json", json.dumps([[True, False, False, False], [False, True, False, False],
                                         [False, False, True, False], [False, False, False, True]]), "numbers"),
    "T-strings": ("T.json", json.dumps([[str(float(i == j)) for j in range(4)] for i in range(4)]), "numbers"),
    "T-nulls": ("T.json", json.dumps([[None] * 4] * 4), "numbers"),
}


@pytest.mark.parametrize("case", sorted(PERCEPTION))
def test_perception_files_with_the_wrong_types_are_refused(case, good, tmp_path):  # noqa: F811
    name, text, word = PERCEPTION[case]
    path = tmp_path / name
    path.write_text(text)
    flag = ["--camera-info", path] if name.startswith("info") else ["--intrinsics", "60,60,32,24",
                                                                     "--T-world-camera", path]
    results, rss = run_cases([_perceive(good, *flag)], tmp_path)
    r = results[0]
    ok = r.code == 2 and len(r.err) == 1 and word in r.err[0] and rss <= MAX_RSS_MB and r.cpu_seconds <= MAX_SECONDS
    MEASURED.append((f"perception:{case}", rss, r.cpu_seconds))
    assert _tally("perception", case, ok), (r.code, r.err, rss)


@pytest.mark.parametrize("depth", ["png8", "png8-rgb"])
def test_an_8_bit_depth_image_is_not_read_as_millimetres(depth, good, tmp_path):  # noqa: F811
    path = tmp_path / "depth8.png"
    img = np.full((48, 64), 200, np.uint8)
    cv2.imwrite(str(path), img if depth == "png8" else np.dstack([img] * 3))
    code, err = run_cli(["perceive", good / "rgb.png", path, "--intrinsics", "60,60,32,24"])
    ok = code == 2 and len(err) == 1 and ("8-bit" in err[0] or "single-channel" in err[0])
    assert _tally("perception", f"depth-{depth}", ok), err
    if depth == "png8":  # an explicit scale is the user's word for it
        code, err = run_cli(["perceive", good / "rgb.png", path, "--intrinsics", "60,60,32,24", "--depth-scale",
                             "0.005", "--no-grasp"])
        assert code in (0, 2) and all("8-bit" not in line for line in err), err


def _noise_cases(tmp_path, good):  # noqa: F811
    garbage_ply = tmp_path / "garbage.ply"
    garbage_ply.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\nx y z\n\x00\x01")
    huge_pam = tmp_path / "huge.pam"
    huge_pam.write_bytes(b"P7\nWIDTH 100000\nHEIGHT 100000\nDEPTH 3\nMAXVAL 255\nTUPLTYPE RGB\nENDHDR\n" + b"\0" * 64)
    huge_hdr = tmp_path / "huge.hdr"
    huge_hdr.write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n" + b"\0" * 64)
    bad_pam = tmp_path / "bad.pam"
    bad_pam.write_bytes(b"P7\nWIDTH 4\nHEIGHT x\nENDHDR\n")
    huge_ply = tmp_path / "huge.ply"
    pts = np.array([[0, 0, 0], [1e300, 0, 0], [0, 1e300, 0], [0, 0, 1e300]] + [[i, i % 3, i % 5] for i in range(20)],
                   float)
    huge_ply.write_text(f"ply\nformat ascii 1.0\nelement vertex {len(pts)}\nproperty double x\n"
                        "property double y\nproperty double z\nend_header\n"
                        + "\n".join(" ".join(map(repr, p)) for p in pts))
    small_ply = tmp_path / "small.ply"
    small_ply.write_text(huge_ply.read_text().replace("1e+300", "0.05"))
    base = ["--intrinsics", "60,60,32,24"]
    return {
        "garbage-ply": ["perceive", good / "rgb.png", good / "depth.png", *base, "--model", garbage_ply],
        "huge-coordinates-ply": ["perceive", good / "rgb.png", good / "depth.png", *base, "--model", huge_ply],
        "tiny-voxel": ["perceive", good / "rgb.png", good / "depth.png", *base, "--model", small_ply,
                       "--voxel-size", "1e-12"],
        "huge-pam-rgb": ["perceive", huge_pam, good / "depth.png", *base],
        "huge-hdr-depth": ["perceive", good / "rgb.png", huge_hdr, *base],
        "bad-pam-mask": ["grasp", bad_pam],
        "huge-pam-mask": ["grasp", huge_pam],
    }


def test_library_noise_never_reaches_stderr(good, tmp_path):  # noqa: F811
    cases = _noise_cases(tmp_path, good)
    results, rss = run_cases(list(cases.values()), tmp_path)
    failures = []
    for (case, _), r in zip(cases.items(), results, strict=True):
        ok = r.code == 2 and len(r.err) == 1 and r.err[0].startswith("kinesym") and rss <= MAX_RSS_MB
        ok = ok and r.cpu_seconds <= MAX_SECONDS and r.seconds <= MAX_WALL_SECONDS
        MEASURED.append((f"noise:{case}", rss, r.cpu_seconds))
        if not _tally("noise", case, ok):
            failures.append(f"{case}: exit {r.code}, {r.err[:4]}")
    assert not failures, "\n".join(failures)


def test_open3d_voxel_errors_are_invalid_parameters():
    from kinesym.perception.model import ObjectModel

    rng = np.random.default_rng(0)
    pts = rng.normal(size=(50, 3))
    for case, (points, voxel) in {"huge-coordinates": (pts * 1e12, 0.005), "tiny-voxel": (pts, 1e-12),
                                  "infinite-voxel": (pts, math.inf), "string-voxel": (pts, "0.01")}.items():
        with pytest.raises(InvalidParameterError):
            ObjectModel.from_points(points, voxel_size=voxel)
        _tally("api-args", f"voxel:{case}", True)


# --- phase estimation, domains, mixtures -------------------------------------------------------------
@pytest.fixture(scope="module")
def promp_and_mixture(valid_files):
    from kinesym.promp import ProMP, ProMPMixture

    root, _, _ = valid_files
    return ProMP.load(root / "promp.npz"), ProMPMixture.load(root / "mixture.npz")


def test_phase_estimation_refuses_what_it_cannot_answer(promp_and_mixture):
    from kinesym.promp import estimate_phase

    promp, mixture = promp_and_mixture
    t = np.linspace(0.0, 0.5, 6)
    y = np.zeros((6, 1))
    cases = {
        "start-1e12": lambda: estimate_phase(promp, [0], t, y, t0_s=1e12),
        "times-1e12": lambda: estimate_phase(promp, [0], t + 1e12, y),
        "mixture": lambda: estimate_phase(mixture, [0], t, y),
        "string": lambda: estimate_phase("promp.npz", [0], t, y),
        "grid-1e7": lambda: estimate_phase(promp, [0], t, y, n_grid=10**7),
        "refine-1e7": lambda: estimate_phase(promp, [0], t, y, n_refine=10**7),
    }
    for case, call in cases.items():
        with pytest.raises(PhaseEstimationError):
            call()
        _tally("phase", case, True)
    assert math.isfinite(estimate_phase(promp, [0], t, y).log_likelihood)


@pytest.mark.parametrize("case", ["name-list", "name-int", "regions-int", "colors-int", "regions-list-of-int",
                                  "skill-demos-negative", "skill-demos-huge", "skill-demos-str", "skill-seed-negative"])
def test_make_domain_checks_its_arguments(case):
    from kinesym.pipeline.domains import make_domain

    args, kwargs = {"name-list": ((["tabletop"],), {}), "name-int": ((3,), {}),
                    "regions-int": (("tabletop",), {"regions": 5}), "colors-int": (("tabletop",), {"colors": 5}),
                    "regions-list-of-int": (("tabletop",), {"regions": [1, 2]}),
                    "skill-demos-negative": (("tabletop",), {"skill_demos": -5}),
                    "skill-demos-huge": (("tabletop",), {"skill_demos": 10**6}),
                    "skill-demos-str": (("tabletop",), {"skill_demos": "8"}),
                    "skill-seed-negative": (("tabletop",), {"skill_seed": -1})}[case]
    with pytest.raises(KinesymError):
        make_domain(*args, **kwargs)
    _tally("api-args", f"make_domain:{case}", True)


@pytest.mark.parametrize("kw", [{"n_init": 10**6}, {"max_iter": 10**9}, {"max_components": 10**5},
                                {"n_components": 10**5}, {"n_init": 2.5}])
def test_mixture_sizes_are_bounded_before_fitting(kw):
    from kinesym.promp import ProMPMixture

    with pytest.raises(InvalidParameterError):
        ProMPMixture(kw.pop("n_components", 2), 5, **kw)
    _tally("api-args", f"mixture:{kw}", True)


@pytest.mark.parametrize("case", ["meta-list", "meta-string", "name-list", "skills-string"])
def test_a_malformed_skill_library_is_one_line_through_collab(case, library_dir, tmp_path):  # noqa: F811
    d = tmp_path / "lib"
    shutil.copytree(library_dir, d)
    doc = json.loads((d / "skills.json").read_text())
    if case == "meta-list":
        doc["meta"] = [1]
    elif case == "meta-string":
        doc["meta"] = "x"
    elif case == "name-list":
        doc["skills"][0]["name"] = ["pick"]
    else:
        doc["skills"] = "pick"
    (d / "skills.json").write_text(json.dumps(doc))
    code, err = run_cli(["collab", "--skills", d, "--out", tmp_path / "c"])
    ok = code == 2 and len(err) == 1 and "skills.json" in err[0] and not (tmp_path / "c").exists()
    assert _tally("skill-files", f"collab:{case}", ok), err


@pytest.mark.parametrize("case", ["skills-null", "skills-missing"])
def test_plan_execute_refuses_a_model_without_its_skill_library(case, valid_files, tmp_path):
    """A stored tabletop model whose skill library is not recorded (or gone) is refused, naming the
    library, and no library is taught into the cache."""
    from hardening_mutations import read_raw, write_raw

    _, made, _ = valid_files
    d = tmp_path / "model"
    shutil.copytree(made["model_dir"], d)
    arrays, header = read_raw(d / "model.npz")
    header["meta"]["domain"] = "tabletop"
    write_raw(d / "model.npz", arrays, header)
    doc = json.loads((d / "problem.json").read_text())
    doc["meta"]["domain"] = "tabletop"
    doc["meta"]["domain_config"] = {"task": "sort", "skills_dir": None if case == "skills-null"
                                    else str(tmp_path / "gone")}
    (d / "problem.json").write_text(json.dumps(doc))
    cache = tmp_path / "cache"
    import os

    old = os.environ.get("KINESYM_CACHE")
    os.environ["KINESYM_CACHE"] = str(cache)
    try:
        code, err = run_cli(["plan", d, "--execute", "--trials", "1"])
    finally:
        if old is None:
            del os.environ["KINESYM_CACHE"]
        else:
            os.environ["KINESYM_CACHE"] = old
    ok = code == 2 and len(err) == 1 and "skills_dir" in err[0] and "skills library" in err[0]
    ok = ok and not cache.exists()
    assert _tally("skill-files", f"plan-execute:{case}", ok), err


def test_batched_phase_estimation_has_the_same_bounds(promp_and_mixture):
    from kinesym.promp.phase_batch import estimate_phases

    promp, mixture = promp_and_mixture
    t = np.linspace(0.0, 0.5, 6)
    y = np.zeros((6, 1))
    cases = {
        "start-1e12": lambda: estimate_phases([promp, promp], [0], t, y, t0_s=1e12),
        "a-mixture": lambda: estimate_phases([promp, mixture], [0], t, y),
        "a-string": lambda: estimate_phases("promp.npz", [0], t, y),
        "grid-1e7": lambda: estimate_phases([promp], [0], t, y, n_grid=10**7),
        "no-models": lambda: estimate_phases([], [0], t, y),
    }
    for case, call in cases.items():
        with pytest.raises(PhaseEstimationError):
            call()
        _tally("phase", f"batch:{case}", True)
    assert math.isfinite(estimate_phases([promp], [0], t, y)[0].log_likelihood)
