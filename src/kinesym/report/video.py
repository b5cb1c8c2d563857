"""A short animation for the report from rendered frames (an animated GIF, written with Pillow)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from kinesym.errors import InvalidParameterError
from kinesym.io import atomic_path


def frames_to_gif(frames: Sequence[np.ndarray], path: str | os.PathLike[str], *, fps: float = 4.0,
                  max_width: int = 480) -> Path:
    """Write RGB frames (each (H, W, 3) uint8) as a looping GIF, downscaled to ``max_width`` px wide.

    Raises
    ------
    InvalidParameterError
        No frames, frames of different sizes or not (H, W, 3) uint8, or ``fps`` not positive.
    """
    if not frames:
        raise InvalidParameterError("frames_to_gif: no frames")
    if not fps > 0:
        raise InvalidParameterError(f"frames_to_gif: fps must be positive, got {fps}")
    shape = np.asarray(frames[0]).shape
    images = []
    for i, frame in enumerate(frames):
        a = np.asarray(frame)
        if a.shape != shape or a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
            raise InvalidParameterError(f"frames_to_gif: frame {i} is {a.shape} {a.dtype}, frame 0 is {shape} uint8")
        img = Image.fromarray(a)
        if img.width > max_width:
            img = img.resize((max_width, round(img.height * max_width / img.width)), Image.Resampling.LANCZOS)
        images.append(img)
    path = Path(path)
    with atomic_path(path) as tmp:
        images[0].save(tmp, "GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    return path
