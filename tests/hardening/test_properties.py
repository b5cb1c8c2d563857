"""Property tests: random and randomly mutated files, and random command lines, give a
KinesymError (API) or exit code 2 with one line (CLI) — never any other exception."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hardening_mutations import read_raw, write_raw
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_hostile_cli import run_cli

from kinesym.errors import KinesymError

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
NPZ = ["promp", "demonstrations", "option-data", "symbolic-model"]
ALL = [*NPZ, "problem", "plan", "contour-csv", "contour-mask"]

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**12, 10**12) | st.floats(allow_nan=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12,
)


def _loader(valid_files, name):
    return next(ld for ld in valid_files[2] if ld.name == name)


def _loads_or_kinesym_error(load, path):
    try:
        load(path)
    except KinesymError as exc:
        assert "\n" not in str(exc)
    # anything else propagates and fails the test


@pytest.mark.parametrize("name", ALL)
def test_random_bytes_are_refused(name, valid_files):
    loader = _loader(valid_files, name)
    work = Path(tempfile.mkdtemp())

    @SETTINGS
    @given(data=st.binary(max_size=3000))
    def check(data):
        path = work / f"random{loader.path.suffix}"
        path.write_bytes(data)
        _loads_or_kinesym_error(loader.load, path)

    try:
        check()
    finally:
        shutil.rmtree(work)


def _array_op(draw_op, a, rng):
    ops = {
        "scale": lambda x: x * 1e300 if x.dtype.kind == "f" else x,
        "drop-row": lambda x: x[1:] if x.ndim and x.shape[0] > 1 else x,
        "transpose": lambda x: x.T,
        "ravel": lambda x: x.ravel(),
        "to-float32": lambda x: x.astype(np.float32) if x.dtype.kind in "fiu" else x,
        "to-int": lambda x: np.nan_to_num(x).astype(np.int64) if x.dtype.kind in "fb" else x,
        "to-bool": lambda x: x.astype(bool),
        "negate": lambda x: -x if x.dtype.kind in "fi" else x,
        "poke": lambda x: _poke(x, rng),
        "empty": lambda x: x[:0],
        "scalar": lambda x: np.array(1.5),
    }
    return ops[draw_op](a)


def _poke(x, rng):
    if x.size == 0 or x.dtype.kind not in "fiu":
        return x
    y = x.astype(float).copy()
    y.flat[rng.integers(0, y.size)] = rng.choice([np.nan, np.inf, -np.inf, 1e308, -1.0, 0.0, 1e9])
    return y


@pytest.mark.parametrize("name", NPZ)
def test_randomly_mutated_npz_files_load_or_raise_kinesym_errors(name, valid_files):
    loader = _loader(valid_files, name)
    arrays, header = read_raw(loader.path)
    names = sorted(arrays)
    meta_keys = sorted(header["meta"])
    work = Path(tempfile.mkdtemp())
    ops = ["scale", "drop-row", "transpose", "ravel", "to-float32", "to-int", "to-bool", "negate", "poke",
           "empty", "scalar"]

    @SETTINGS
    @given(array=st.sampled_from(names), op=st.sampled_from(ops), key=st.sampled_from(meta_keys),
           value=json_values, touch_meta=st.booleans(), seed=st.integers(0, 2**16))
    def check(array, op, key, value, touch_meta, seed):
        a2 = dict(arrays)
        h2 = json.loads(json.dumps(header))
        a2[array] = _array_op(op, arrays[array], np.random.default_rng(seed))
        if touch_meta:
            h2["meta"][key] = value
        path = work / "m.npz"
        write_raw(path, a2, h2)
        _loads_or_kinesym_error(loader.load, path)

    try:
        check()
    finally:
        shutil.rmtree(work)


def test_randomly_mutated_problem_files_load_or_raise_kinesym_errors(valid_files):
    loader = _loader(valid_files, "problem")
    doc = json.loads(loader.path.read_text())
    work = Path(tempfile.mkdtemp())

    def paths(obj, prefix=()):
        yield prefix
        if isinstance(obj, dict):
            for k, v in obj.items():
                yield from paths(v, (*prefix, k))
        elif isinstance(obj, list):
            for i, v in enumerate(obj[:3]):
                yield from paths(v, (*prefix, i))

    spots = [p for p in paths(doc) if p]

    @SETTINGS
    @given(spot=st.sampled_from(spots), value=json_values)
    def check(spot, value):
        d = json.loads(json.dumps(doc))
        node = d
        for k in spot[:-1]:
            node = node[k]
        node[spot[-1]] = value
        path = work / "problem.json"
        path.write_text(json.dumps(d))
        _loads_or_kinesym_error(loader.load, path)

    try:
        check()
    finally:
        shutil.rmtree(work)


# --- command lines --------------------------------------------------------------------------
def _commands(root, model_dir, bad):
    return {
        ("promp", "fit"): {"pos": [root / "demos.npz", bad], "--out": None, "--n-basis": "int", "--width": "float",
                           "--prior-strength": "float", "--plot": None},
        ("promp", "condition"): {"pos": [root / "promp.npz", bad], "--dims": "dims", "--values": "float",
                                 "--phases": "float", "--noise": "float", "--n-steps": "int", "--out": None,
                                 "--context": "flag"},
        ("grasp",): {"pos": [root / "contour.csv", root / "mask.png", bad], "--order": "int", "--friction": "float",
                     "--max-width": "float", "--n-samples": "int", "--threshold": "float",
                     "--ranking": ["width", "curvature", "x"], "--no-force-closure": "flag"},
        ("plan",): {"pos": [model_dir, bad], "--planner": ["vi", "pyperplan", "x"], "--trials": "int",
                    "--max-options": "int", "--plan": None, "--json": "flag"},
        ("symbols", "learn"): {"pos": [], "--domain": ["treasure", "nope"], "--data": [root / "data.npz", bad],
                               "--min-samples": "int", "--out": None, "--seed": "int"},
        ("domains", "render"): {"pos": [], "--domain": ["treasure", "playroom", "x"], "--steps": "int",
                                "--out": None, "--seed": "int"},
    }


def _value(kind, draw, out):
    if kind is None:
        return draw(st.sampled_from([out, out + ".png", out + ".xyz", "/proc/x", "", "-"]))
    if kind == "int":
        return draw(st.sampled_from(["-1", "0", "1", "3", "x", "1e3", "99999999999999999999"]))
    if kind == "float":
        return draw(st.sampled_from(["nan", "inf", "-1", "0", "0.5", "1e308", "abc", "2"]))
    if kind == "dims":
        return draw(st.sampled_from(["0", "0,1", "q1", "99", "-1", "", "x,x"]))
    return draw(st.sampled_from([str(k) for k in kind]))


def test_random_command_lines_exit_0_or_2_with_one_error_line(valid_files, tmp_path):
    root, made, _ = valid_files
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 nonsense")
    commands = _commands(root, made["model_dir"], bad)
    out = str(tmp_path / "out")
    reached = []

    @settings(max_examples=40, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
    @given(data=st.data())
    def check(data):
        draw = data.draw
        cmd = draw(st.sampled_from(sorted(commands)))
        spec = commands[cmd]
        argv = list(cmd)
        if spec["pos"]:
            argv.append(str(draw(st.sampled_from(spec["pos"]))))
        flags = [f for f in spec if f != "pos"]
        for flag in draw(st.lists(st.sampled_from(flags), max_size=5, unique=True)):
            argv.append(flag)
            if spec[flag] != "flag":
                argv.append(_value(spec[flag], draw, out))
        argv += draw(st.lists(st.sampled_from(["--bogus", "extra", "--", "-x"]), max_size=1))
        code, err = run_cli(argv)
        reached.append(code == 0 or bool(err) and "see --help" not in err[-1])
        assert code in (0, 2), (argv, code, err[-3:])
        if code == 2:
            assert len(err) == 1 and "Traceback" not in err[0], (argv, err[:5])
        shutil.rmtree(tmp_path / "out", ignore_errors=True)

    check()
    assert sum(reached) >= 5  # not only usage errors: the handlers ran on these arguments
