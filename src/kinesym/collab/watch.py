"""Watched partner motions: seeded primitives at seeded tables, seen by the chest camera.

The robot's side of :class:`~kinesym.sim.partner_watch.WatchScene`: the glove is the largest
blob of :data:`~kinesym.sim.human.GLOVE_COLOR` in the frame, lifted to 3D from the depth at its
pixel centroid and moved to the world with the camera's pose (:func:`kinesym.perception.locate`);
the objects on the partner's side are found the same way by their colours. No ground-truth pose
enters a :class:`~kinesym.sim.partner_watch.WatchedMotion`'s ``glove`` or ``targets``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError, ModelFileError, ObjectNotFound
from kinesym.io import load_npz, save_npz
from kinesym.perception import locate
from kinesym.perception.camera import camera_to_world
from kinesym.robots import DEFAULT_ROBOT
from kinesym.sim.collab_layout import OBJECT_COLORS
from kinesym.sim.human import GLOVE_COLOR
from kinesym.sim.partner_primitives import PRIMITIVES, PartnerTable, TableTargets, sample_primitive
from kinesym.sim.partner_watch import WatchedMotion, WatchScene
from kinesym.types import RGBDFrame


def _world_centroid(frame: RGBDFrame, color: str) -> np.ndarray:
    return camera_to_world(frame.T_world_camera, locate(frame, color, plan=False).centroid)


def perceive_glove(frame: RGBDFrame) -> np.ndarray:
    """World position (3,) of the glove's visible centroid (m); raises ObjectNotFound if unseen."""
    return _world_centroid(frame, GLOVE_COLOR)


def perceive_objects(frame: RGBDFrame, colors: Iterable[str] = OBJECT_COLORS) -> dict[str, np.ndarray]:
    """World centres (3,) of the objects of ``colors`` found in ``frame`` (m), by colour."""
    found = {}
    for color in colors:
        try:
            found[color] = _world_centroid(frame, color)
        except ObjectNotFound:
            continue
    return found


def watch_motions(
    scene: WatchScene,
    primitives: Sequence[str] = PRIMITIVES,
    n_per_primitive: int = 10,
    *,
    seed: int = 0,
    frame_hz: float = 15.0,
) -> list[WatchedMotion]:
    """``n_per_primitive`` watched motions of each primitive, each at its own seeded table.

    Motion ``k`` of primitive ``i`` uses the seed sequence ``(seed, i, k)``, so sets drawn with
    different ``seed`` never share a motion and a subset of primitives gives the same motions.

    Raises
    ------
    InvalidParameterError
        Unknown primitive, ``n_per_primitive < 1`` or a negative seed.
    """
    unknown = [p for p in primitives if p not in PRIMITIVES]
    if unknown:
        raise InvalidParameterError(f"unknown primitives {unknown}; known: {PRIMITIVES}")
    if isinstance(n_per_primitive, bool) or not isinstance(n_per_primitive, int) or n_per_primitive < 1:
        raise InvalidParameterError(f"n_per_primitive must be an integer >= 1, got {n_per_primitive!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
    out = []
    for name in primitives:
        for k in range(n_per_primitive):
            rng = np.random.default_rng([seed, PRIMITIVES.index(name), k])
            try:
                table = PartnerTable.sample(rng, scene.reachable)
                prim = sample_primitive(rng, name, table, scene.rest, reachable=scene.reachable)
            except KinesymError as exc:
                raise InvalidParameterError(f"could not draw {name} motion {k} (seed {seed}): {exc}") from None
            out.append(scene.watch(prim, table, perceive_glove, perceive_objects=perceive_objects, frame_hz=frame_hz))
    return out


def cached_watch(n_per_primitive: int, seed: int, cache_dir: str | os.PathLike[str] | None = None,
                 *, frame_hz: float = 15.0, robot: str = DEFAULT_ROBOT) -> list[WatchedMotion]:
    """:func:`watch_motions` of every primitive in a new :class:`WatchScene` with ``robot`` (a key of
    :data:`kinesym.robots.ROBOT_SPECS`: its camera mount), kept in ``cache_dir``.

    The file ``watched_seed{seed}_n{n}_{hz}hz.npz`` (``watched_{robot}_seed…`` for another robot than
    the default) is read if it exists (watching costs ~0.1 s of CPU a frame) and written otherwise;
    without ``cache_dir`` nothing is kept.
    """
    stem = "watched" if robot == DEFAULT_ROBOT else f"watched_{robot}"
    path = None if cache_dir is None else Path(cache_dir) / f"{stem}_seed{seed}_n{n_per_primitive}_{frame_hz:g}hz.npz"
    if path is not None and path.is_file():
        return load_watched(path)
    with WatchScene(robot) as scene:
        motions = watch_motions(scene, n_per_primitive=n_per_primitive, seed=seed, frame_hz=frame_hz)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_watched(path, motions)
    return motions


WATCHED_KIND = "watched_motions"


def save_watched(path: str | os.PathLike[str], motions: Sequence[WatchedMotion]) -> Path:
    """Write watched motions as one ``.npz`` (kind ``"watched_motions"``): frames stacked, labels in the header."""
    if not motions:
        raise InvalidParameterError("save_watched needs at least one motion")
    arrays = {
        "t": np.concatenate([m.t for m in motions]),
        "glove": np.concatenate([m.glove for m in motions]),
        "truth": np.concatenate([m.truth for m in motions]),
        "phase": np.concatenate([m.phase for m in motions]),
        "lengths": np.array([m.t.shape[0] for m in motions]),
    }
    meta = {"motions": [{"primitive": m.primitive, "target": m.target, "onset_s": m.onset_s,
                         "arrival_s": m.arrival_s, "speed_factor": m.speed_factor, "targets": m.targets.to_dict()}
                        for m in motions]}
    return save_npz(path, WATCHED_KIND, arrays, meta)


def load_watched(path: str | os.PathLike[str]) -> list[WatchedMotion]:
    """Read motions written by :func:`save_watched`; a malformed file raises ModelFileError."""
    arrays, meta = load_npz(path, WATCHED_KIND)
    try:
        lengths = np.asarray(arrays["lengths"], dtype=int)
        ends = np.cumsum(lengths)
        out = []
        for k, info in enumerate(meta["motions"]):
            sl = slice(int(ends[k] - lengths[k]), int(ends[k]))
            out.append(WatchedMotion(str(info["primitive"]), str(info["target"]), arrays["t"][sl].astype(float),
                                     arrays["glove"][sl].astype(float), TableTargets(**info["targets"]),
                                     arrays["truth"][sl].astype(float), arrays["phase"][sl].astype(float),
                                     float(info["onset_s"]), float(info["arrival_s"]), float(info["speed_factor"])))
        if len(out) != lengths.shape[0] or int(ends[-1]) != arrays["t"].shape[0]:
            raise ValueError("frame counts do not add up")
    except (KeyError, TypeError, ValueError, IndexError, KinesymError) as exc:
        raise ModelFileError(f"{path}: not a valid watched-motions file ({exc})") from None
    return out


__all__ = ["cached_watch", "load_watched", "perceive_glove", "perceive_objects", "save_watched", "watch_motions"]
