"""Image files checked from their header before decoding: a 100 000 × 100 000 PNG of a few
kilobytes is refused instead of being decoded into tens of gigabytes."""

from __future__ import annotations

import os
from pathlib import Path

from kinesym.errors import KinesymError
from kinesym.validate.limits import LIMITS


def image_size(path: str | os.PathLike[str]) -> tuple[int, int] | None:
    """``(width, height)`` from an image file's header (None if Pillow cannot tell)."""
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        return None
    import stat

    try:
        if not stat.S_ISREG(os.stat(path).st_mode):  # a FIFO or device: Pillow would block or read forever
            return None
    except OSError:
        return None
    try:
        Image.MAX_IMAGE_PIXELS = None  # we apply our own limit, without Pillow's warning
        with Image.open(path) as im:
            return int(im.size[0]), int(im.size[1])
    except Exception:  # unreadable: the decoder that follows reports it in its own words
        return None


def check_image_file(path: str | os.PathLike[str], error: type[KinesymError]) -> None:
    """Raise ``error`` if ``path``'s header announces more than ``LIMITS.max_pixels`` pixels."""
    size = image_size(path)
    if size is not None and size[0] * size[1] > LIMITS.max_pixels:
        raise error(f"{Path(path)}: image of {size[0]} x {size[1]} pixels is larger than the "
                    f"{LIMITS.max_pixels} pixels accepted")
