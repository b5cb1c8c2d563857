"""Calibration files of a real RGB-D camera: intrinsics (CameraInfo) and extrinsics (4×4).

Intrinsics (:func:`load_camera_info`), YAML or JSON, in either of the two forms ROS writes:

* a ``sensor_msgs/CameraInfo`` message (``rostopic echo`` / ``ros2 topic echo``): ``K``
  (or ROS 2's ``k``) as 9 numbers row-major, ``D``/``d``, ``width``, ``height``,
  ``distortion_model``;
* a calibration file (``camera_calibration_parsers``): ``camera_matrix: {rows: 3, cols: 3,
  data: [...]}``, ``distortion_coefficients: {data: [...]}``, ``image_width``, ``image_height``.

A nested 3×3 list is accepted for ``K`` too. Distortion (``plumb_bob`` /
``rational_polynomial``, or ``equidistant`` for fisheye) is removed by
:func:`undistort_frame` — colour bilinearly, depth by nearest neighbour (interpolating
depth would invent points between foreground and background).

Extrinsics (:func:`load_transform`): a 4×4 matrix in JSON (nested list, 16 numbers, or an
object with one such value) or CSV (4 rows of 4 numbers, commas or spaces); it must be rigid.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from kinesym.errors import FrameError

#: Tolerance on ``R^T R = I`` and the bottom row ``[0, 0, 0, 1]`` of an extrinsics matrix.
RIGID_TOL = 1e-4


@dataclass(frozen=True, eq=False)
class CameraInfo:
    """Pinhole intrinsics and distortion of one camera.

    Attributes
    ----------
    K : ndarray, shape (3, 3)
        ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``, pixels.
    D : ndarray, shape (k,)
        Distortion coefficients (OpenCV order; empty or zeros = none).
    width, height : int
        Image size the calibration is for, pixels.
    distortion_model : str
        ``plumb_bob``, ``rational_polynomial`` or ``equidistant``.
    """

    K: np.ndarray
    D: np.ndarray
    width: int
    height: int
    distortion_model: str = "plumb_bob"

    @property
    def distorted(self) -> bool:
        return bool(self.D.size and np.any(self.D != 0))


#: Largest image side a camera info may state (pixels).
MAX_IMAGE_SIDE = 100_000


def _read_text(path: Path, where: str) -> str:
    """The file's UTF-8 text (a regular file of at most 32 MiB); else a :class:`FrameError` naming ``where``."""
    from kinesym.safe_open import MAX_TEXT_BYTES, read_text

    return read_text(path, limit=MAX_TEXT_BYTES, what=where.split(" '")[0], error=FrameError)


def _yaml_without_aliases(text: str, where: str) -> Any:
    """``yaml.safe_load`` that refuses anchors and aliases (a "billion laughs" file expands
    exponentially); camera-info files never need them."""
    import yaml

    class NoAliasLoader(yaml.SafeLoader):
        def compose_node(self, parent: Any, index: Any) -> Any:
            event = self.peek_event()
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
                raise FrameError(f"{where}: YAML anchors and aliases (&, *) are not accepted")
            return super().compose_node(parent, index)

    return yaml.load(text, Loader=NoAliasLoader)  # noqa: S506  (a SafeLoader subclass)


def _read_mapping(path: Path, what: str) -> Any:
    text = _read_text(path, f"{what} {str(path)!r}")
    if path.suffix.lower() == ".json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise FrameError(f"{what} {str(path)!r} is not valid JSON: {exc}") from None
    import yaml

    try:
        return _yaml_without_aliases(text, f"{what} {str(path)!r}")  # YAML 1.1 is a superset of JSON
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FrameError(f"{what} {str(path)!r} is not valid YAML: {first}") from None


def _field(doc: dict, names: tuple[str, ...]) -> Any:
    for name in names:
        if name in doc:
            value = doc[name]
            return value.get("data") if isinstance(value, dict) else value
    return None


def _leaves(value: Any, depth: int = 0) -> Any:
    """Yield the leaves of nested lists (JSON arrays); deeper than a matrix is refused."""
    if isinstance(value, list | tuple) and depth < 3:
        for v in value:
            yield from _leaves(v, depth + 1)
    else:
        yield value


def _numbers(value: Any, where: str) -> np.ndarray:
    """Nested lists of JSON numbers as an array; strings, booleans and nulls are refused (not parsed)."""
    for leaf in _leaves(value):
        if isinstance(leaf, bool) or not isinstance(leaf, int | float):
            raise FrameError(f"{where} must be numbers, got {type(leaf).__name__} {leaf!r:.40}")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise FrameError(f"{where} must be numbers, got {value!r:.60}") from None
    if not np.all(np.isfinite(a)):
        raise FrameError(f"{where} has non-finite values")
    return a


def load_camera_info(path: str | os.PathLike[str]) -> CameraInfo:
    """Read intrinsics from a CameraInfo YAML/JSON (module docstring: accepted forms).

    Raises
    ------
    FrameError
        Missing/unparseable file, no ``K``/``camera_matrix``, a malformed or non-pinhole ``K``
        (non-positive focal lengths, bottom row not ``[0, 0, 1]``), missing or bad image size,
        an unknown distortion model.
    """
    path = Path(path)
    where = f"camera info {str(path)!r}"
    doc = _read_mapping(path, "camera info")
    if not isinstance(doc, dict):
        raise FrameError(f"{where}: expected a mapping with K/camera_matrix, width, height")
    raw_k = _field(doc, ("K", "k", "camera_matrix", "intrinsics"))
    if raw_k is None:
        raise FrameError(f"{where}: no K, k or camera_matrix (keys: {', '.join(map(str, doc)) or 'none'})")
    K = _numbers(raw_k, f"{where}: K")
    if K.size != 9:
        raise FrameError(f"{where}: K must have 9 numbers (3×3), got {K.size}")
    K = K.reshape(3, 3)
    if not (K[0, 0] > 0 and K[1, 1] > 0) or not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0:
        raise FrameError(f"{where}: K is not a pinhole matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0")
    raw_d = _field(doc, ("D", "d", "distortion_coefficients"))
    D = np.zeros(0) if raw_d is None else _numbers(raw_d, f"{where}: D").ravel()
    model = str(doc.get("distortion_model") or "plumb_bob")
    if model not in ("plumb_bob", "rational_polynomial", "equidistant", "none"):
        raise FrameError(f"{where}: distortion model {model!r} is not supported "
                         "(plumb_bob, rational_polynomial, equidistant)")
    if model == "equidistant" and D.size not in (0, 4):
        raise FrameError(f"{where}: the equidistant model has 4 coefficients, got {D.size}")
    if model != "equidistant" and D.size not in (0, 4, 5, 8, 12, 14):
        raise FrameError(f"{where}: {D.size} distortion coefficients (OpenCV takes 4, 5, 8, 12 or 14)")
    size = []
    for names in (("width", "image_width"), ("height", "image_height")):
        value = next((doc[n] for n in names if n in doc), None)
        if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value <= MAX_IMAGE_SIDE \
                or value != int(value):
            raise FrameError(f"{where}: {names[0]} must be a positive integer, got {value!r}")
        size.append(int(value))
    return CameraInfo(K=K, D=D, width=size[0], height=size[1], distortion_model=model)


def undistort_frame(rgb: np.ndarray, depth: np.ndarray, info: CameraInfo) -> tuple[np.ndarray, np.ndarray]:
    """Remove lens distortion; the result is a pinhole image with the same ``K``.

    Parameters
    ----------
    rgb : ndarray, shape (H, W, 3) uint8
    depth : ndarray, shape (H, W) float, metres
    info : CameraInfo
        Must match the image size.

    Returns
    -------
    (rgb, depth)
        Colour remapped bilinearly, depth by nearest neighbour (pixels mapped from outside
        the image become holes, 0).
    """
    h, w = depth.shape
    if (w, h) != (info.width, info.height) or rgb.shape[:2] != (h, w):
        raise FrameError(f"the camera info is for {info.width}×{info.height} images, the frame is {w}×{h} "
                         f"(colour {rgb.shape[1]}×{rgb.shape[0]})")
    if not info.distorted:
        return rgb, depth
    if info.distortion_model == "equidistant":
        maps = cv2.fisheye.initUndistortRectifyMap(info.K, info.D, np.eye(3), info.K, (w, h), cv2.CV_32FC1)
    else:
        maps = cv2.initUndistortRectifyMap(info.K, info.D, None, info.K, (w, h), cv2.CV_32FC1)
    rgb_u = cv2.remap(rgb, *maps, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    depth_u = cv2.remap(np.nan_to_num(depth.astype(np.float32)), *maps, interpolation=cv2.INTER_NEAREST,
                        borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return rgb_u, depth_u


def check_rigid(T: np.ndarray, where: str) -> np.ndarray:
    """``T`` as a (4, 4) float array if it is a rigid transform (rotation + translation), else FrameError."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise FrameError(f"{where}: expected a 4×4 matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise FrameError(f"{where}: the matrix has non-finite values")
    R = T[:3, :3]
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=RIGID_TOL):
        raise FrameError(f"{where}: the bottom row must be [0, 0, 0, 1], got {T[3].tolist()}")
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > RIGID_TOL or np.linalg.det(R) <= 0:
        raise FrameError(f"{where}: not a rigid transform (the rotation part is not orthonormal with det +1; "
                         f"max |RᵀR − I| = {err:.2g})")
    return T


def load_transform(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a rigid 4×4 transform from JSON or CSV (module docstring: accepted forms).

    Raises
    ------
    FrameError
        Missing/unparseable file, not 16 numbers, or not rigid (:func:`check_rigid`).
    """
    path = Path(path)
    where = f"transform {str(path)!r}"
    if path.suffix.lower() == ".json":
        doc = _read_mapping(path, "transform")
        if isinstance(doc, dict):
            values = [v for v in doc.values() if isinstance(v, list)]
            if len(values) != 1:
                raise FrameError(f"{where}: an object must hold exactly one matrix (keys: {', '.join(doc)})")
            doc = values[0]
        a = _numbers(doc, where)
    else:
        text = _read_text(path, where)
        rows = [line.replace(",", " ").split() for line in text.splitlines()
                if line.strip() and not line.lstrip().startswith("#")]
        try:
            a = np.array([[float(x) for x in row] for row in rows], dtype=float)
        except ValueError:
            raise FrameError(f"{where}: expected 4 rows of 4 numbers") from None
    if a.size != 16:
        raise FrameError(f"{where}: expected 16 numbers (4×4), got {a.size}")
    return check_rigid(a.reshape(4, 4), where)
