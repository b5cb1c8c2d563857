"""The taught handover models kept between runs of ``kinesym handover``.

Teaching one direction (its kinesthetic demonstrations and the Interaction ProMP fitted on
them) is a deterministic function of the settings that shape the demonstrations (robot,
seed, number of demos, camera size and rate, basis functions, demonstration speeds) and of
the code that simulates, perceives and fits. :func:`cached_model` keeps each taught model
under the cache (:func:`kinesym.collab.cache.default_cache`: ``$KINESYM_CACHE`` or
``~/.cache/kinesym``), keyed by those settings and a digest of that code
(:func:`handover_code_digest`); a run with the same key loads it instead of teaching again,
and gets the same model, so the same trials (``kinesym handover --no-cache`` teaches anyway).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinesym.errors import KinesymError

if TYPE_CHECKING:
    from kinesym.pipeline.handover_run import HandoverConfig, HandoverModel

#: Packages and modules whose code decides a taught handover model.
_CODE = ("kinesym.sim", "kinesym.perception", "kinesym.promp", "kinesym.robots", "kinesym.pipeline.handover",
         "kinesym.pipeline.handover_run")


def handover_code_digest() -> str:
    """A short digest of the simulation, perception, ProMP and handover code (a cached model must match)."""
    import importlib

    h = hashlib.sha256()
    for name in _CODE:
        module = importlib.import_module(name)
        src = Path(module.__file__)
        files = sorted(src.parent.glob("*.py")) if src.name == "__init__.py" else [src]
        for f in files:
            h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:12]


def model_key(cfg: HandoverConfig, direction: str) -> str:
    """The cache key of ``direction``'s model under ``cfg`` (only the settings teaching reads)."""
    taught = {"robot": cfg.robot, "seed": cfg.seed, "n_demos": cfg.n_demos, "width": cfg.width,
              "height": cfg.height, "frame_hz": cfg.frame_hz, "n_basis": cfg.n_basis,
              "demo_speeds": list(cfg.demo_speeds), "direction": direction}
    text = json.dumps(taught, sort_keys=True)
    return f"handover-{cfg.robot}-{direction}-{handover_code_digest()}-{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def cached_model(cfg: HandoverConfig, direction: str, teach: Callable[[], HandoverModel], *,
                 use_cache: bool = True) -> HandoverModel:
    """``direction``'s model from the cache, or ``teach()`` and keep its result there (``use_cache=False``:
    teach, and keep nothing)."""
    from kinesym.collab.cache import default_cache
    from kinesym.io import atomic_directory, load_json, save_json
    from kinesym.pipeline.handover_run import HandoverModel
    from kinesym.promp import ProMP

    if not use_cache:
        return teach()
    path = default_cache() / model_key(cfg, direction)
    try:
        meta = load_json(path / "model.json", "handover-taught-model")
        return HandoverModel(direction, ProMP.load(path / "promp.npz"), np.asarray(meta["goal_offset"], float),
                             int(meta["n_demos"]))
    except (KinesymError, OSError, KeyError, TypeError, ValueError):
        pass  # absent or unreadable: teach
    model = teach()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_directory(path, force=True) as tmp:
            model.promp.save(tmp / "promp.npz")
            save_json(tmp / "model.json", "handover-taught-model",
                      {"goal_offset": model.goal_offset.tolist(), "n_demos": model.n_demos,
                       "direction": direction, "key": path.name})
    except (KinesymError, OSError):
        pass  # a cache that cannot be written only costs the next run its teaching
    return model


__all__ = ["cached_model", "handover_code_digest", "model_key"]
