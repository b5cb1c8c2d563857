"""Media inlined into the HTML report as ``data:`` URIs, shrunk to fit a byte budget.

Base64 makes every byte 4/3 as large, so the budgets here are in *encoded* bytes — what the
page actually weighs. A PNG over its budget is downscaled (Lanczos) and re-encoded until it
fits; a GIF keeps every ``k``-th frame at a smaller size; an MP4/WebM cannot be re-encoded
without a codec, so it is inlined whole or left out. Every change is described in
:attr:`Embedded.note` so the page can say what was altered.
"""

from __future__ import annotations

import base64
import io
import math
from dataclasses import dataclass
from pathlib import Path

from PIL import Image, ImageSequence

from kinesym.errors import InvalidParameterError

_MIME = {
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".gif": "image/gif",
    ".mp4": "video/mp4",
    ".webm": "video/webm",
}
VIDEO_SUFFIXES = (".mp4", ".webm")


@dataclass(frozen=True)
class Embedded:
    """One medium ready for the page.

    Attributes
    ----------
    name : str
        File name it came from.
    mime : str
        MIME type of ``uri``'s payload.
    uri : str | None
        ``data:`` URI, or None if the medium was left out (too large, unreadable).
    size_px : tuple[int, int] | None
        (width, height) of the inlined image, None for video or left out.
    note : str
        What was changed to fit (empty if inlined unchanged).
    """

    name: str
    mime: str
    uri: str | None
    size_px: tuple[int, int] | None
    note: str = ""

    @property
    def encoded_bytes(self) -> int:
        return len(self.uri) if self.uri else 0


def encoded_size(n_bytes: int) -> int:
    """Length of the base64 encoding of ``n_bytes`` bytes (RFC 4648: 4 chars per 3 bytes)."""
    return 4 * ((n_bytes + 2) // 3)


def _uri(mime: str, data: bytes) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def mime_of(path: Path) -> str:
    """MIME type by suffix; raises InvalidParameterError for a type the report cannot show."""
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise InvalidParameterError(f"report media {str(path)!r}: unsupported type (use {', '.join(sorted(_MIME))})")
    return mime


def _encode(img: Image.Image, fmt: str) -> bytes:
    buf = io.BytesIO()
    if fmt == "JPEG":
        img.convert("RGB").save(buf, "JPEG", quality=85)
    else:
        img.save(buf, fmt)
    return buf.getvalue()


def embed_image(path: Path, budget: int) -> Embedded:
    """Inline a PNG/JPEG, downscaling it (Lanczos) until its encoding fits ``budget``."""
    mime = mime_of(path)
    data = path.read_bytes()
    with Image.open(io.BytesIO(data)) as opened:
        img = opened.copy()
    size = img.size
    if encoded_size(len(data)) <= budget:
        return Embedded(path.name, mime, _uri(mime, data), size)
    fmt = "JPEG" if mime == "image/jpeg" else "PNG"
    # bytes ~ pixels: start at the area ratio's square root, then shrink by 0.85 while too large
    scale = 0.95 * (budget / encoded_size(len(data))) ** 0.5 / 0.85
    while True:
        scale *= 0.85
        w, h = max(1, round(size[0] * scale)), max(1, round(size[1] * scale))
        data = _encode(img.resize((w, h), Image.Resampling.LANCZOS), fmt)
        if encoded_size(len(data)) <= budget or min(w, h) <= 16:
            break
    note = f"downscaled from {size[0]}×{size[1]} to {w}×{h} px to keep the page small"
    if encoded_size(len(data)) > budget:
        return Embedded(path.name, mime, None, None, f"left out: larger than the {budget // 1000} kB budget")
    return Embedded(path.name, mime, _uri(mime, data), (w, h), note)


def embed_gif(path: Path, budget: int) -> Embedded:
    """Inline an animated GIF; over ``budget``, keep every k-th frame at a smaller size until it fits."""
    data = path.read_bytes()
    if encoded_size(len(data)) <= budget:
        with Image.open(io.BytesIO(data)) as img:
            size = img.size
        return Embedded(path.name, "image/gif", _uri("image/gif", data), size)
    with Image.open(io.BytesIO(data)) as img:
        frames = [f.convert("RGB") for f in ImageSequence.Iterator(img)]
        duration = int(img.info.get("duration", 100))
    size = frames[0].size
    # bytes ~ frames x pixels: split the needed reduction evenly between frame rate and area
    ratio = budget / encoded_size(len(data))
    step = max(1, math.ceil(ratio ** -0.5))
    scale = min(1.0, 0.9 * (ratio * step) ** 0.5)
    for _ in range(8):
        w, h = max(1, round(size[0] * scale)), max(1, round(size[1] * scale))
        kept = [f.resize((w, h), Image.Resampling.LANCZOS) for f in frames[::step]]
        buf = io.BytesIO()
        kept[0].save(buf, "GIF", save_all=True, append_images=kept[1:], duration=duration * step, loop=0)
        data = buf.getvalue()
        if encoded_size(len(data)) <= budget:
            note = (f"{len(kept)} of {len(frames)} frames, {w}×{h} px instead of {size[0]}×{size[1]}, "
                    "to keep the page small")
            return Embedded(path.name, "image/gif", _uri("image/gif", data), (w, h), note)
        step, scale = step + 1, scale * 0.8
    return Embedded(path.name, "image/gif", None, None, f"left out: larger than the {budget // 1000} kB budget")


def embed_video(path: Path, budget: int) -> Embedded:
    """Inline an MP4/WebM whole if its encoding fits ``budget``; otherwise leave it out (and say so)."""
    mime = mime_of(path)
    data = path.read_bytes()
    if encoded_size(len(data)) > budget:
        return Embedded(path.name, mime, None, None,
                        f"left out: {len(data) / 1e6:.1f} MB is over the page's {budget / 1e6:.1f} MB video budget "
                        f"(the file is beside this page: {path.name})")
    return Embedded(path.name, mime, _uri(mime, data), None)


def embed(path: Path, budget: int) -> Embedded:
    """Dispatch on the suffix: still image, animated GIF or video."""
    suffix = path.suffix.lower()
    mime_of(path)
    try:
        if suffix == ".gif":
            return embed_gif(path, budget)
        if suffix in VIDEO_SUFFIXES:
            return embed_video(path, budget)
        return embed_image(path, budget)
    except OSError as exc:  # missing, unreadable or not an image (PIL raises UnidentifiedImageError, an OSError)
        return Embedded(path.name, _MIME[suffix], None, None, f"left out: cannot read it ({exc})")
