"""Recogniser files: a directory with ``recognizer.json`` and one ProMP ``.npz`` per primitive.

``recognizer.json`` (kind ``"partner_recognizer"``, version 1) holds the settings (``n_basis``,
``noise``, ``speeds``, ``horizon_s``, ``onset_m``), the prior over primitives and the list of
primitives; ``<primitive>.npz`` is that primitive's :class:`~kinesym.promp.ProMP` in its own
format (:mod:`kinesym.promp.store`, validated on load). The directory is written as a unit
(:func:`kinesym.io.atomic_directory`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import atomic_directory, load_json, save_json
from kinesym.promp import ProMP
from kinesym.sim.partner_primitives import PRIMITIVES

if TYPE_CHECKING:
    from kinesym.collab.recognition import PartnerRecognizer

KIND = "partner_recognizer"
VERSION = 1
INDEX = "recognizer.json"


def save_recognizer(rec: PartnerRecognizer, path: str | os.PathLike[str]) -> Path:
    """Write a fitted recogniser to the directory ``path`` (replaced as a whole); returns it."""
    target = Path(path)
    names = list(rec.models_)
    with atomic_directory(target, owned=[INDEX, *(f"{n}.npz" for n in PRIMITIVES)]) as tmp:
        for name in names:
            rec.models_[name].save(tmp / f"{name}.npz")
        save_json(tmp / INDEX, KIND, {
            "primitives": names, "prior": rec.prior_, "n_basis": rec.n_basis, "noise": rec.noise,
            "speeds": list(rec.speeds), "horizon_s": rec.horizon_s, "onset_m": rec.onset_m, "frame": rec.frame,
            "n_grid": rec.n_grid, "n_refine": rec.n_refine,
        }, version=VERSION)
    return target


def load_recognizer(path: str | os.PathLike[str]) -> PartnerRecognizer:
    """Read a directory written by :func:`save_recognizer`.

    Raises
    ------
    ModelFileError
        Missing index or model files, another kind or version, unknown primitives, settings out
        of range, or a model whose dims do not match its primitive.
    """
    from kinesym.collab.recognition import PartnerRecognizer, model_dims

    root = Path(path)
    doc = load_json(root / INDEX, KIND, versions=(VERSION,))
    try:
        names = [str(n) for n in doc["primitives"]]
        unknown = [n for n in names if n not in PRIMITIVES]
        if unknown or not names or len(set(names)) != len(names):
            raise ValueError(f"primitives must be distinct names of {PRIMITIVES}, got {names}")
        rec = PartnerRecognizer(int(doc["n_basis"]), prior=dict(doc["prior"]), noise=float(doc["noise"]),
                                speeds=tuple(float(s) for s in doc["speeds"]), horizon_s=float(doc["horizon_s"]),
                                onset_m=float(doc["onset_m"]), frame=str(doc["frame"]),
                                n_grid=int(doc["n_grid"]), n_refine=int(doc["n_refine"]))
    except (KeyError, TypeError, ValueError, KinesymError) as exc:
        raise ModelFileError(f"{root / INDEX}: invalid recogniser settings ({exc})") from None
    models = {}
    for name in names:
        model = ProMP.load(root / f"{name}.npz")
        dims = model_dims(name, rec.frame)
        if model.dim_names_ != dims or model.n_basis != rec.n_basis:
            raise ModelFileError(f"{root / (name + '.npz')}: dims {model.dim_names_} / {model.n_basis} basis "
                                 f"do not fit primitive {name!r} (expected {dims}, {rec.n_basis})")
        models[name] = model
    rec.models_ = models
    try:
        rec._check_prior()
    except KinesymError as exc:
        raise ModelFileError(f"{root / INDEX}: {exc}") from None
    rec.reset()
    return rec
