"""The demonstrations file: a list of :class:`~kinesym.types.Demonstration` in one ``.npz``.

Format (``kinesym.io`` kind ``"demonstrations"``, version 1). Ragged demos are concatenated
along time; ``offsets`` (N+1,) delimits them (demo i is rows ``offsets[i]:offsets[i+1]``):

    t              (sum T_i,)       seconds, each demo's own clock
    joints         (sum T_i, J)     the n trajectory dims (radians for joints)
    object_state   (sum T_i, k)     the k >= 0 context dims per step; demos recorded with a
                                    constant (k,) context are flagged in ``object_constant``
                                    and restored as (k,)
    object_constant (N,) bool
    offsets        (N+1,) int64
    extra__<key>   (sum T_i, k)     one array per key of ``Demonstration.extra`` (every demo
                                    must carry the same keys)

Metadata: ``{"n_demos", "dim_names", "context_names", "joint_names", "extra_keys",
"demo_meta": [per-demo meta dicts], ...}`` plus whatever the caller passes as ``meta``;
``dim_names`` is ``context_names + joint_names``. Files without ``context_names`` (written
before contexts had their own size) hold the paper's 9-D grasp state: k = 9 and the names are
``dim_names[:9]`` and ``dim_names[9:]``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import DemonstrationError
from kinesym.io import save_npz
from kinesym.types import GRASP_STATE_NAMES, Demonstration
from kinesym.validate import Array, Int, ListOf, MapOf, Opt, Schema, Str, Struct
from kinesym.validate.schema import Context

KIND = "demonstrations"
VERSION = 1

#: Names of the paper's 16-D object–robot state (eq. 4): centroid, grasp point 1, grasp point 2, 7 joints.
OBJECT_ROBOT_DIM_NAMES: tuple[str, ...] = (*GRASP_STATE_NAMES, *(f"q{j}" for j in range(1, 8)))
#: The context size of files that do not name their context (the paper's grasp state).
LEGACY_CONTEXT_DIMS = len(GRASP_STATE_NAMES)


def default_dim_names(n_dims: int) -> tuple[str, ...]:
    """The paper's names for D = 16 (``obj_c_x .. obj_g2_z, q1 .. q7``), else ``y0 .. y{D-1}``."""
    if n_dims == len(OBJECT_ROBOT_DIM_NAMES):
        return OBJECT_ROBOT_DIM_NAMES
    return tuple(f"y{d}" for d in range(n_dims))


def save_demonstrations(
    path: str | os.PathLike[str], demos: Sequence[Demonstration], meta: Mapping[str, Any] | None = None
) -> Path:
    """Write demonstrations to a versioned ``.npz`` (format in the module docstring), atomically.

    Raises
    ------
    DemonstrationError
        If ``demos`` is empty, holds non-Demonstration items, or the demos disagree on their
        channel names (and so on the number of context and trajectory dims) or on the keys of
        ``extra``.
    """
    if len(demos) == 0:
        raise DemonstrationError("no demonstrations to save")
    for i, demo in enumerate(demos):
        if not isinstance(demo, Demonstration):
            raise DemonstrationError(f"demo {i} is a {type(demo).__name__}, not a Demonstration")
    first = demos[0]
    keys = sorted(first.extra)
    for i, demo in enumerate(demos):
        if demo.context_names != first.context_names or demo.joint_names != first.joint_names:
            raise DemonstrationError(f"demo {i} has channels {list(demo.dim_names)}, demo 0 has {list(first.dim_names)}")
        if sorted(demo.extra) != keys:
            raise DemonstrationError(f"demo {i} has extra keys {sorted(demo.extra)}, demo 0 has {keys}")
    lengths = [d.t.shape[0] for d in demos]
    arrays: dict[str, np.ndarray] = {
        "t": np.concatenate([d.t for d in demos]),
        "joints": np.concatenate([d.joints for d in demos]),
        "object_state": np.concatenate(
            [np.broadcast_to(d.object_state, (d.t.shape[0], first.n_context)) for d in demos]
        ),
        "object_constant": np.array([d.object_state.ndim == 1 for d in demos]),
        "offsets": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
    }
    for key in keys:
        parts = []
        for i, demo in enumerate(demos):
            value = np.asarray(demo.extra[key], dtype=float)
            value = value.reshape(value.shape[0], -1) if value.ndim >= 1 else value.reshape(1, 1)
            if value.shape[0] != demo.t.shape[0]:
                raise DemonstrationError(f"demo {i}: extra[{key!r}] has {value.shape[0]} rows for {demo.t.shape[0]} steps")
            parts.append(value)
        arrays[f"extra__{key}"] = np.concatenate(parts)
    header = {
        **dict(meta or {}),
        "n_demos": len(demos),
        "dim_names": list(first.dim_names),
        "context_names": list(first.context_names),
        "joint_names": list(first.joint_names),
        "extra_keys": keys,
        "demo_meta": [dict(d.meta) for d in demos],
    }
    return save_npz(path, KIND, arrays, header, version=VERSION)


def _channel_names(meta: dict[str, Any]) -> tuple[list[str], list[str]]:
    """(context names, joint names) of a file's metadata; legacy files: the first 9 dim names."""
    names = list(meta["dim_names"])
    if "context_names" not in meta:
        return names[:LEGACY_CONTEXT_DIMS], names[LEGACY_CONTEXT_DIMS:]
    return list(meta["context_names"]), list(meta.get("joint_names") or names[len(meta["context_names"]):])


def _check_demos(arrays: dict[str, np.ndarray], meta: dict[str, Any], ctx: Context) -> None:
    """Offsets delimit non-empty demos, times increase within each, extras match the rows."""
    offsets, n, total = arrays["offsets"], ctx.symbols["N"], ctx.symbols["T"]
    if n < 1 or offsets[0] != 0 or offsets[-1] != total:
        ctx.fail("offsets", f"must run from 0 to the {total} stored steps, got {offsets[0]}..{offsets[-1]}")
    if meta["n_demos"] != n:
        ctx.fail("n_demos", f"is {meta['n_demos']} but the arrays hold {n} demonstrations")
    k, n_joints = ctx.symbols["k"], ctx.symbols["J"]
    context, joints = _channel_names(meta)
    if len(context) != k:
        ctx.fail("context_names" if "context_names" in meta else "object_state",
                 f"{len(context)} context names for {k} context dims")
    if len(joints) != n_joints:
        ctx.fail("joint_names", f"has {len(joints)} names for {n_joints} trajectory dims")
    if list(meta["dim_names"]) != [*context, *joints]:
        ctx.fail("dim_names", "must be context_names followed by joint_names")
    if meta.get("demo_meta") is not None and len(meta["demo_meta"]) != n:
        ctx.fail("demo_meta", f"has {len(meta['demo_meta'])} entries for {n} demonstrations")
    t = arrays["t"]
    for i in range(n):
        steps = np.diff(t[offsets[i]:offsets[i + 1]])
        if (steps <= 0).any():
            ctx.fail("t", f"demo {i}: time stamps must increase (step {int(np.argmax(steps <= 0)) + 1})")
    for key in meta.get("extra_keys") or []:
        ctx.array(f"extra__{key}", Array("real", shape=("T", f"k_{key}")))


#: What a ``demonstrations`` file holds (module docstring); ``Schema.load`` checks all of it.
SCHEMA = Schema(
    kind=KIND,
    versions=(VERSION,),
    meta=Struct({
        "n_demos": Int(ge=1),
        "dim_names": ListOf(Str(nonempty=True), unique=True),
        "context_names": Opt(ListOf(Str(nonempty=True), unique=True)),
        "joint_names": Opt(ListOf(Str(nonempty=True), unique=True, min_len=1)),
        "extra_keys": Opt(ListOf(Str(pattern=r"[A-Za-z0-9_.-]+"), unique=True)),
        "demo_meta": Opt(ListOf(MapOf())),
    }),
    arrays={
        "t": Array("real", shape=("T",)),
        "joints": Array("real", shape=("T", "J")),
        "object_state": Array("real", shape=("T", "k")),
        "object_constant": Array("bool", shape=("N",)),
        "offsets": Array("integer", shape=("N+1",), increasing=True),
    },
    checks=(_check_demos,),
)


def load_demonstrations(path: str | os.PathLike[str]) -> list[Demonstration]:
    """Read a file written by :func:`save_demonstrations`.

    Raises
    ------
    ModelFileError
        If the file is missing, foreign, of another version or breaks :data:`SCHEMA`
        (shapes, dtypes, offsets, non-increasing time stamps, NaN).
    """
    arrays, meta, _ = SCHEMA.load(path)
    t, joints, obj = arrays["t"], arrays["joints"], arrays["object_state"]
    offsets, constant = arrays["offsets"], arrays["object_constant"]
    extra_keys = list(meta.get("extra_keys") or [])
    extras = {key: arrays[f"extra__{key}"] for key in extra_keys}
    context_names, joint_names = _channel_names(meta)
    n = constant.shape[0]
    demo_meta = list(meta.get("demo_meta") or [{}] * n)
    demos = []
    for i in range(n):
        lo, hi = int(offsets[i]), int(offsets[i + 1])
        state = obj[lo] if constant[i] else obj[lo:hi]
        demos.append(
            Demonstration(
                t=t[lo:hi],
                object_state=state,
                joints=joints[lo:hi],
                extra={key: v[lo:hi] for key, v in extras.items()},
                meta=dict(demo_meta[i]),
                context_names=tuple(context_names),
                joint_names=tuple(joint_names),
            )
        )
    return demos
