"""Every loader of kinesym, with a valid file and the hostile variants it must refuse.

To cover a new loader, add a :class:`Loader` to :func:`loaders`: how to build a valid file,
how to load it, which error each family of damage must raise, and its semantic mutations
(the generic container/array/metadata ones are added from its schema automatically).
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hardening_mutations import (  # noqa: F401  (re-exported for the tests)
    Mutation,
    array_mutations,
    container_mutations,
    edit_meta,
    json_container_mutations,
    json_edit,
    json_field_mutations,
    meta_mutations,
)

from kinesym.domains import make_domain
from kinesym.errors import ContourError, DataSetError, ModelFileError
from kinesym.grasp.contour import as_contour, load_contour
from kinesym.pipeline.domains import load_option_data
from kinesym.planning.planfile import read_plan_file, write_plan_file
from kinesym.planning.problem_io import SCHEMA as PROBLEM_SCHEMA
from kinesym.planning.problem_io import load_problem
from kinesym.promp import (
    ProMP,
    ProMPMixture,
    load_demonstrations,
    load_motion_model,
    mixture_store,
    save_demonstrations,
)
from kinesym.promp import dataset as demo_store
from kinesym.promp import store as promp_store
from kinesym.promp.synthetic import reach_demos
from kinesym.symbols import SymbolicModel, collect, learn_model, model_schema
from kinesym.symbols import data as option_store
from kinesym.symbols.ppddl import write_planning_files


@dataclass
class Loader:
    """A loader under test."""

    name: str
    path: Path
    load: Callable[[Path], Any]
    errors: dict[str, tuple[type[Exception], ...]]
    mutations: list[Mutation] = field(default_factory=list)


# --- valid files ------------------------------------------------------------------------------
def build_valid_files(root: Path) -> dict[str, Any]:
    """Write one valid file of every kind under ``root``; returns paths and objects."""
    demos = reach_demos(4, steps=(30, 40), seed=1)
    for d in demos:
        d.extra["ee"] = np.zeros((d.t.shape[0], 3))
    save_demonstrations(root / "demos.npz", demos)
    model = ProMP(5).fit(demos)
    model.save(root / "promp.npz")
    ProMPMixture(2, 5, context_dims=range(9)).fit(demos).save(root / "mixture.npz")
    data = collect(make_domain("treasure"), 200, seed=4)
    data.save(root / "data.npz")
    sym = learn_model(data, seed=0)
    model_dir = root / "model"
    sym.save(model_dir)
    write_planning_files(sym, model_dir, make_domain("treasure"), seed=0, data=data, goal=[sym.symbols[-1].name], n_starts=3)
    problem, _ = load_problem(model_dir / "problem.json")
    write_plan_file(root / "plan.txt", problem, [problem.operators[0].name])
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    (root / "contour.csv").write_text("x,y\n" + "\n".join(f"{40 * np.cos(a):.6f},{20 * np.sin(a):.6f}" for a in t))
    mask = np.zeros((60, 80), np.uint8)
    mask[15:45, 20:60] = 255
    import cv2

    cv2.imwrite(str(root / "mask.png"), mask)
    return {"problem": problem, "model_dir": model_dir, "symbolic": sym, "data": data}


# --- semantic mutations -----------------------------------------------------------------------
def _promp_semantic() -> list[Mutation]:
    def neg_diag(m, a):
        c = a["weight_cov"].copy()
        c[np.diag_indices_from(c)] *= -1
        a["weight_cov"] = c

    def asym(m, a):
        c = a["weight_cov"].copy()
        c[0, 1] += 1.0 + abs(c).max()
        a["weight_cov"] = c

    return [
        ("cov-not-psd", "content", edit_meta(neg_diag)),
        ("cov-asymmetric", "content", edit_meta(asym)),
        ("dim-names-repeat", "content", edit_meta(lambda m, a: m["dim_names"].__setitem__(1, m["dim_names"][0]))),
        ("n_basis-float", "content", edit_meta(lambda m, a: m.update(n_basis=5.0))),
        ("n_basis-fraction", "content", edit_meta(lambda m, a: m.update(n_basis=5.5))),
        ("n_basis-bool", "content", edit_meta(lambda m, a: m.update(n_basis=True))),
        ("n_basis-huge", "content", edit_meta(lambda m, a: m.update(n_basis=10**9))),
        ("n_basis-mismatch", "content", edit_meta(lambda m, a: m.update(n_basis=4))),
        ("width-nan", "content", edit_meta(lambda m, a: m.update(width=float("nan")))),
        ("ridge-negative", "content", edit_meta(lambda m, a: m.update(ridge=-1.0))),
        ("n_demos-mismatch", "content", edit_meta(lambda m, a: m.update(n_demos=m["n_demos"] + 1))),
        ("noise-negative", "content", edit_meta(lambda m, a: a.update(noise_var=-a["noise_var"]))),
        ("durations-zero", "content", edit_meta(lambda m, a: a.update(durations=0 * a["durations"]))),
        ("mean-inf", "content", edit_meta(lambda m, a: a.update(weight_mean=np.full_like(a["weight_mean"], np.inf)))),
    ]


def _demo_semantic() -> list[Mutation]:
    def t_back(m, a):
        t = a["t"].copy()
        t[2] = t[1]
        a["t"] = t

    return [
        ("offsets-decreasing", "content", edit_meta(lambda m, a: a.update(offsets=a["offsets"][::-1].copy()))),
        ("offsets-not-from-0", "content", edit_meta(lambda m, a: a.update(offsets=a["offsets"] + 1))),
        ("offsets-short", "content", edit_meta(lambda m, a: a.update(offsets=a["offsets"] // 2))),
        ("time-not-increasing", "content", edit_meta(t_back)),
        ("n_demos-mismatch", "content", edit_meta(lambda m, a: m.update(n_demos=99))),
        ("dim-names-short", "content", edit_meta(lambda m, a: m.update(dim_names=m["dim_names"][:3]))),
        ("extra-key-without-array", "content", edit_meta(lambda m, a: m["extra_keys"].append("ghost"))),
        ("constant-flag-ints", "content", edit_meta(lambda m, a: a.update(object_constant=a["object_constant"].astype(int) + 2))),
    ]


def _data_semantic() -> list[Mutation]:
    def episode_back(m, a):
        e = a["episode"].copy()
        e[-1] = 0
        e[0] = e.max() + 1
        a["episode"] = e

    def unavailable(m, a):
        av = a["available"].copy()
        av[3, a["option"][3]] = False
        a["available"] = av

    def with_option(value):
        def fn(m, a):
            o = a["option"].copy()
            o[0] = value(m)
            a["option"] = o

        return fn

    return [
        ("episode-decreasing", "content", edit_meta(episode_back)),
        ("episode-negative", "content", edit_meta(lambda m, a: a.update(episode=a["episode"] - 5))),
        ("episode-float-nan", "content", edit_meta(lambda m, a: a.update(episode=np.where(a["episode"] > 0, np.nan, 0.0)))),
        ("executed-unavailable", "content", edit_meta(unavailable)),
        ("option-out-of-range", "content", edit_meta(with_option(lambda m: len(m["options"])))),
        ("option-negative", "content", edit_meta(with_option(lambda m: -1))),
        ("option-float", "content", edit_meta(lambda m, a: a.update(option=a["option"].astype(float)))),
        ("reward-inf", "content", edit_meta(lambda m, a: a.update(reward=a["reward"] + np.inf))),
        ("available-not-0-1", "content", edit_meta(lambda m, a: a.update(available=a["available"].astype(int) * 2))),
        ("state-names-repeat", "content", edit_meta(lambda m, a: m["state_names"].__setitem__(1, m["state_names"][0]))),
        ("unknown-domain", "content", edit_meta(lambda m, a: m.update(domain="atlantis"))),
        ("one-option-name-short", "content", edit_meta(lambda m, a: m["options"].pop())),
        ("seed-negative", "content", edit_meta(lambda m, a: m.update(seed=-3))),
    ]


def _symbolic_semantic() -> list[Mutation]:
    def first(key):
        return lambda m: m[key][0]

    def op_outcome(m):
        return m["operators"][0]["outcomes"][0]

    def dup_outcome(m, a):
        op = m["operators"][0]
        op["outcomes"] = [dict(op["outcomes"][0], probability=0.9), dict(op["outcomes"][0], probability=0.9)]

    def constrained_stranger(m, a):
        s = next(s for s in m["symbols"] if s["constrained"])
        s["constrained"] = [v for v in range(len(m["state_names"])) if v not in s["variables"]][:1] or [0]

    def overlap(m, a):
        m["factors"][1] = list(m["factors"][1]) + [m["factors"][0][0]]

    def scale_zero(m, a):
        i = next(i for i, s in enumerate(m["symbols"]) if s["constrained"])
        a[f"sym{i}_scale"] = 0 * a[f"sym{i}_scale"]

    return [
        ("factor-index-out-of-range", "content", edit_meta(lambda m, a: first("symbols")(m).update(factor=99))),
        ("variable-index-out-of-range", "content", edit_meta(lambda m, a: first("symbols")(m)["variables"].append(500))),
        ("factor-variable-negative", "content", edit_meta(lambda m, a: m["factors"][0].append(-1))),
        ("probability-above-1", "content", edit_meta(lambda m, a: op_outcome(m).update(probability=1.5))),
        ("probability-negative", "content", edit_meta(lambda m, a: op_outcome(m).update(probability=-0.2))),
        ("probabilities-sum-above-1", "content", edit_meta(dup_outcome)),
        ("reward-nan", "content", edit_meta(lambda m, a: op_outcome(m).update(reward=float("nan")))),
        ("reward-string", "content", edit_meta(lambda m, a: op_outcome(m).update(reward="-1"))),
        ("precondition-unknown-symbol", "content", edit_meta(lambda m, a: m["operators"][0]["precondition"].append("ghost_s9"))),
        ("add-unknown-symbol", "content", edit_meta(lambda m, a: op_outcome(m)["add"].append("ghost_s9"))),
        ("symbol-names-repeat", "content", edit_meta(lambda m, a: m["symbols"][1].update(name=m["symbols"][0]["name"]))),
        ("operator-option-unknown", "content", edit_meta(lambda m, a: m["operators"][0].update(option="fly"))),
        ("classifier-gamma-negative", "content", edit_meta(lambda m, a: next(iter(m["classifiers"].values())).update(gamma=-1.0))),
        ("constrained-not-in-variables", "content", edit_meta(constrained_stranger)),
        ("factors-overlap", "content", edit_meta(overlap)),
        ("kde-scale-zero", "content", edit_meta(scale_zero)),
        ("state-names-repeat", "content", edit_meta(lambda m, a: m["state_names"].__setitem__(1, m["state_names"][0]))),
    ]


def _problem_semantic() -> list[Mutation]:
    def p(d):
        return d["problem"]

    def outcome(d):
        return p(d)["operators"][0]["outcomes"][0]

    def dup_ops(d):
        p(d)["operators"].append(dict(p(d)["operators"][0]))

    def sum_above(d):
        op = p(d)["operators"][0]
        op["outcomes"] = [dict(op["outcomes"][0], probability=0.7), dict(op["outcomes"][0], probability=0.7)]

    return [
        ("goal-unknown-predicate", "content", json_edit(lambda d: p(d)["goal"].append("ghost"))),
        ("init-unknown-predicate", "content", json_edit(lambda d: p(d)["init"].append("ghost"))),
        ("goal-empty", "content", json_edit(lambda d: p(d).update(goal=[]))),
        ("predicates-repeat", "content", json_edit(lambda d: p(d)["predicates"].append(p(d)["predicates"][0]))),
        ("probability-negative", "content", json_edit(lambda d: outcome(d).update(probability=-0.1))),
        ("probability-nan", "content", json_edit(lambda d: outcome(d).update(probability=float("nan")))),
        ("probabilities-sum-above-1", "content", json_edit(sum_above)),
        ("reward-string", "content", json_edit(lambda d: outcome(d).update(reward="x"))),
        ("reward-infinite", "content", json_edit(lambda d: outcome(d).update(reward=float("inf")))),
        ("option-number", "content", json_edit(lambda d: p(d)["operators"][0].update(option=3))),
        ("operator-names-repeat", "content", json_edit(dup_ops)),
        ("partition-float", "content", json_edit(lambda d: p(d)["operators"][0].update(partition=1.5))),
        ("meta-symbols-not-a-predicate", "content", json_edit(lambda d: d["meta"]["symbols"].update(ghost="x"))),
        ("meta-seed-negative", "content", json_edit(lambda d: d["meta"].update(seed=-1))),
    ]


def _text(data: bytes | str) -> Callable[[Path, Path], None]:
    def make(src: Path, dst: Path) -> None:
        dst.write_bytes(data if isinstance(data, bytes) else data.encode())

    return make


def _png(width: int, height: int) -> bytes:
    """A PNG whose (valid, CRC-correct) header announces ``width`` x ``height``, with no image data."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(b"\x00" * 64)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def _mask_png(value: int) -> Callable[[Path, Path], None]:
    def make(src: Path, dst: Path) -> None:
        import cv2

        cv2.imwrite(str(dst), np.full((40, 50), value, np.uint8))

    return make


def _single_pixel(src: Path, dst: Path) -> None:
    import cv2

    m = np.zeros((40, 50), np.uint8)
    m[20, 25] = 255
    cv2.imwrite(str(dst), m)


# --- the registry -----------------------------------------------------------------------------
def loaders(root: Path, made: dict[str, Any]) -> list[Loader]:
    """Every loader with all its hostile variants."""
    model_errors = {"container": (ModelFileError,), "content": (ModelFileError,)}
    npz = [
        ("promp", root / "promp.npz", promp_store.SCHEMA, lambda p: ProMP.load(p), model_errors, _promp_semantic()),
        ("promp-mixture", root / "mixture.npz", mixture_store.SCHEMA, load_motion_model, model_errors, []),
        ("demonstrations", root / "demos.npz", demo_store.SCHEMA, load_demonstrations, model_errors, _demo_semantic()),
        ("option-data", root / "data.npz", option_store.SCHEMA, load_option_data,
         {"container": (ModelFileError,), "content": (DataSetError,)}, _data_semantic()),
        ("symbolic-model", made["model_dir"] / "model.npz", model_schema.SCHEMA, SymbolicModel.load, model_errors,
         _symbolic_semantic()),
    ]
    out = []
    for name, path, schema, load, errors, semantic in npz:
        muts = (container_mutations() + array_mutations(path)
                + meta_mutations(dict(schema.meta.fields), lambda h: h["meta"]) + semantic)
        out.append(Loader(name, path, load, errors, muts))
    problem_doc = PROBLEM_SCHEMA.doc.fields
    problem_muts = (json_container_mutations()
                    + json_field_mutations(dict(problem_doc["problem"].fields), lambda d: d["problem"], "problem.")
                    + json_field_mutations(dict(problem_doc["meta"].spec.fields), lambda d: d["meta"], "meta.")
                    + _problem_semantic())
    out.append(Loader("problem", made["model_dir"] / "problem.json", load_problem, model_errors, problem_muts))
    problem = made["problem"]
    op = problem.operators[0].name
    plan_muts = [
        ("unknown-action", "content", _text("(fly_to_the_moon)\n")),
        ("two-actions-one-line", "content", _text(f"({op}) ({op})\n")),
        ("no-parentheses", "content", _text(f"{op}\n")),
        ("empty-parentheses", "content", _text("()\n")),
        ("binary", "content", _text(bytes(range(256)) * 8)),
        ("nested-parentheses", "content", _text(f"(({op}))\n")),
        ("outcome-index-out-of-range", "content", _text(f"({op}__o99)\n")),
        ("too-large", "content", _text(b"; " + b"x" * (17 << 20) + b"\n")),
    ]
    out.append(Loader("plan", root / "plan.txt", lambda p: read_plan_file(p, problem), model_errors, plan_muts))
    contour_errors = {"container": (ContourError,), "content": (ContourError,)}

    def load_points(p: Path) -> Any:
        return as_contour(load_contour(p)[0])

    csv_muts = [
        ("empty", "content", _text("")),
        ("binary", "content", _text(bytes(range(256)) * 8)),
        ("non-numeric", "content", _text("x,y\n1,2\n3,abc\n")),
        ("three-columns", "content", _text("1,2,3\n4,5,6\n")),
        ("nan-rows", "content", _text("\n".join(f"{np.cos(a)},{np.sin(a)}" for a in np.linspace(0, 6, 20)) + "\nnan,1\n")),
        ("complex", "content", _text("1+2j,3\n4,5\n")),
        ("figure-eight", "content", _text("\n".join(f"{np.sin(2 * a)},{np.sin(a)}" for a in np.linspace(0, 6.2, 50)))),
        ("self-crossing-bow-tie", "content", _text("0,0\n60,30\n60,0\n0,30\n0,20\n-1,10\n")),
        ("collinear", "content", _text("\n".join(f"{i},{2 * i}" for i in range(10)))),
        ("huge-coordinates", "content", _text("\n".join(f"{1e9 * np.cos(a)},{np.sin(a)}" for a in np.linspace(0, 6, 20)))),
    ]
    out.append(Loader("contour-csv", root / "contour.csv", load_points, contour_errors, csv_muts))
    mask_muts = [
        ("empty", "content", _text(b"")),
        ("truncated", "content", lambda s, d: d.write_bytes(s.read_bytes()[:40])),
        ("not-an-image", "content", _text(b"\x89PNG\r\n\x1a\nnot really")),
        ("all-background", "content", _mask_png(0)),
        ("fills-the-image", "content", _mask_png(255)),
        ("header-announces-10-gigapixels", "content", _text(_png(100_000, 100_000))),
        ("header-announces-0-pixels", "content", _text(_png(0, 0))),
        ("single-pixel-object", "content", _single_pixel),
        ("text-with-png-suffix", "content", _text("x,y\n1,2\n")),
    ]
    out.append(Loader("contour-mask", root / "mask.png", load_points, contour_errors, mask_muts))
    return out


def describe(loaders_: list[Loader]) -> dict[str, int]:
    """Number of hostile cases per loader."""
    return {ld.name: len(ld.mutations) for ld in loaders_}


_ = json  # json is used by mutations via json_edit
