"""Pinhole camera maths: intrinsics, OpenGL conversions, back-projection, depth holes.

Conventions
-----------
* Pixel coordinates ``(u, v)``: ``u`` = column, ``v`` = row, the *centre* of pixel
  ``(row r, column c)`` is at ``(u, v) = (c, r)`` (OpenCV's convention).
* The camera's **optical frame**: x right, y down, z forward (along the optical axis), metres.
  A point ``X = (x, y, z)`` projects to ``u = fx x / z + cx``, ``v = fy y / z + cy``
  (Hartley & Zisserman, *Multiple View Geometry*, eq. 6.5, without skew).
* Depth images hold ``z`` (distance along the optical axis, not along the ray) in metres;
  ``0`` or ``NaN`` marks a hole.

OpenGL / PyBullet bridge (used by the tests here and by ``kinesym.sim``'s chest camera)
--------------------------------------------------------------------------------------
PyBullet returns 4×4 matrices as 16 floats in column-major (OpenGL) order; every function
below accepts either that flat form or a proper (4, 4) row-major array.

* :func:`intrinsics_from_fov` — ``K`` of ``p.computeProjectionMatrixFOV(fov, W / H, ...)``
  (``fov`` is the *vertical* field of view).
* :func:`intrinsics_from_projection` — ``K`` of any OpenGL projection matrix:
  ``fx = P00 W / 2``, ``fy = P11 H / 2``, ``cx = (1 − P02) W / 2 − ox``,
  ``cy = (1 + P12) H / 2 − oy`` (image row 0 is the top row, as ``p.getCameraImage``
  returns it). The offsets depend on where the renderer samples a pixel:
  ``renderer="tiny"`` (PyBullet's ``ER_TINY_RENDERER``, the default) samples column ``c`` at
  the pixel *corner* and flips rows, so ``ox = 0``, ``oy = 1`` — measured: with these, every
  back-projected table pixel lies on the table plane to < 1 µm, while the pixel-centre
  offsets leave a 1.1 mm bias at 1 m; ``renderer="opengl"`` (hardware OpenGL, pixel-centre
  sampling) uses ``ox = oy = ½``.
* :func:`depth_from_opengl_buffer` — metric ``z`` from the non-linear depth buffer ``d ∈ [0, 1]``:
  ``z = f n / (f − (f − n) d)`` (inverse of the perspective depth mapping, OpenGL spec §13.8
  with the default depth range); ``d = 1`` (nothing hit) becomes a hole.
* :func:`T_world_camera_from_view_matrix` / :func:`view_matrix_from_T_world_camera` — the
  view matrix maps world points to OpenGL eye coordinates (x right, y up, z backward); the
  optical frame is the eye frame turned by π about x, so
  ``T_world_camera = (diag(1, −1, −1, 1) · V)⁻¹``; :func:`camera_to_world` maps optical-frame
  points with it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinesym.errors import FrameError, InvalidParameterError, ObjectNotFound

#: Optical frame (x right, y down, z forward) from OpenGL eye frame (x right, y up, z back).
_GL_TO_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])

#: Principal-point offsets ``(ox, oy)`` in pixels per renderer (see the module docstring).
_SAMPLING_OFFSETS = {"tiny": (0.0, 1.0), "opengl": (0.5, 0.5)}


def _offsets(renderer: str) -> tuple[float, float]:
    try:
        return _SAMPLING_OFFSETS[renderer]
    except KeyError:
        raise InvalidParameterError(f"renderer must be one of {sorted(_SAMPLING_OFFSETS)}, got {renderer!r}") from None


def _as_matrix4(m: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    """A (4, 4) row-major float array from a (4, 4) array or PyBullet's flat column-major 16."""
    a = np.asarray(m, dtype=float)
    if a.shape == (16,):
        a = a.reshape(4, 4, order="F")
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise InvalidParameterError(f"{name} must be a finite (4, 4) matrix or 16 floats, got shape {a.shape}")
    return a


def intrinsics(fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """The (3, 3) intrinsics matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` (pixels)."""
    vals = np.array([fx, fy, cx, cy], dtype=float)
    if not np.all(np.isfinite(vals)) or fx <= 0 or fy <= 0:
        raise FrameError(f"intrinsics must be finite with fx, fy > 0, got fx={fx}, fy={fy}, cx={cx}, cy={cy}")
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def intrinsics_from_fov(width: int, height: int, fov_deg: float, *, renderer: str = "tiny") -> np.ndarray:
    """Intrinsics of a square-pixel camera with vertical field of view ``fov_deg``.

    Matches ``p.computeProjectionMatrixFOV(fov_deg, width / height, near, far)``.

    Parameters
    ----------
    width, height : int
        Image size in pixels.
    fov_deg : float
        Vertical field of view in degrees, in (0, 180).
    renderer : {"tiny", "opengl"}
        Pixel sampling convention of the renderer (module docstring).

    Returns
    -------
    K : ndarray, shape (3, 3)
    """
    if width < 1 or height < 1:
        raise InvalidParameterError(f"image size must be positive, got {width}x{height}")
    if not 0.0 < fov_deg < 180.0:
        raise InvalidParameterError(f"fov_deg must be in (0, 180), got {fov_deg}")
    f = 0.5 * height / np.tan(np.deg2rad(fov_deg) / 2.0)
    ox, oy = _offsets(renderer)
    return intrinsics(f, f, width / 2.0 - ox, height / 2.0 - oy)


def intrinsics_from_projection(
    projection: Sequence[float] | np.ndarray, width: int, height: int, *, renderer: str = "tiny"
) -> np.ndarray:
    """Intrinsics equivalent to an OpenGL projection matrix rendered at ``width`` × ``height``.

    Parameters
    ----------
    projection : array, shape (4, 4) or (16,) column-major
    width, height : int
        Image size in pixels.
    renderer : {"tiny", "opengl"}
        Pixel sampling convention of the renderer (module docstring).

    Returns
    -------
    K : ndarray, shape (3, 3)
    """
    ox, oy = _offsets(renderer)
    P = _as_matrix4(projection, "projection")
    return intrinsics(
        P[0, 0] * width / 2.0,
        P[1, 1] * height / 2.0,
        (1.0 - P[0, 2]) * width / 2.0 - ox,
        (1.0 + P[1, 2]) * height / 2.0 - oy,
    )


def depth_from_opengl_buffer(buf: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric depth along the optical axis from an OpenGL depth buffer.

    Parameters
    ----------
    buf : ndarray, shape (H, W)
        Depth-buffer values in [0, 1] (``p.getCameraImage(...)[3]``).
    near, far : float
        Clip planes of the projection in metres, ``0 < near < far``.

    Returns
    -------
    depth : ndarray, shape (H, W), float32
        ``z = far near / (far − (far − near) buf)`` in metres; 0 where ``buf >= 1``
        (background at the far plane is a hole, as for a real sensor with no return).
    """
    if not (0.0 < near < far) or not np.isfinite(far):
        raise InvalidParameterError(f"need 0 < near < far, got near={near}, far={far}")
    d = np.asarray(buf, dtype=np.float64)
    z = far * near / (far - (far - near) * d)
    z[~(d < 1.0)] = 0.0
    return z.astype(np.float32)


def T_world_camera_from_view_matrix(view: Sequence[float] | np.ndarray) -> np.ndarray:
    """Pose of the optical frame in the world from an OpenGL view matrix.

    Parameters
    ----------
    view : array, shape (4, 4) or (16,) column-major
        World → eye transform (``p.computeViewMatrix``).

    Returns
    -------
    T_world_camera : ndarray, shape (4, 4)
        Maps optical-frame points (x right, y down, z forward) to world points.
    """
    T_cam_world = _GL_TO_OPTICAL @ _as_matrix4(view, "view")
    R, t = T_cam_world[:3, :3], T_cam_world[:3, 3]
    T = np.eye(4)
    T[:3, :3] = R.T
    T[:3, 3] = -R.T @ t
    return T


def view_matrix_from_T_world_camera(T_world_camera: np.ndarray) -> list[float]:
    """The OpenGL view matrix (PyBullet's flat column-major 16 floats) of an optical-frame pose."""
    T = _as_matrix4(T_world_camera, "T_world_camera")
    R, t = T[:3, :3], T[:3, 3]
    T_cam_world = np.eye(4)
    T_cam_world[:3, :3] = R.T
    T_cam_world[:3, 3] = -R.T @ t
    return list((_GL_TO_OPTICAL @ T_cam_world).ravel(order="F"))


def camera_to_world(T_world_camera: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map optical-frame points to the world: ``X_world = R X + t`` with ``T_world_camera = [R t; 0 1]``.

    Parameters
    ----------
    T_world_camera : array, shape (4, 4)
        Pose of the optical frame in the world.
    points : array, shape (..., 3)
        Points in the optical frame (m); one point or any stack of them.

    Returns
    -------
    ndarray, shape (..., 3)
        The same points in the world frame (m).
    """
    T = np.asarray(T_world_camera, dtype=float)
    return np.asarray(points, dtype=float) @ T[:3, :3].T + T[:3, 3]


def valid_depth(depth: np.ndarray) -> np.ndarray:
    """Boolean mask, shape (H, W), of pixels with a finite, positive depth."""
    d = np.asarray(depth)
    with np.errstate(invalid="ignore"):
        return np.isfinite(d) & (d > 0)


def backproject(u: np.ndarray, v: np.ndarray, z: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Lift pixels with depth to optical-frame points (inverse of the pinhole projection).

    Parameters
    ----------
    u, v : array, shape (N,)
        Pixel coordinates (column, row).
    z : array, shape (N,)
        Depth along the optical axis in metres.
    K : ndarray, shape (3, 3)

    Returns
    -------
    points : ndarray, shape (N, 3)
        ``((u − cx) z / fx, (v − cy) z / fy, z)`` in metres.
    """
    u, v, z = (np.asarray(a, dtype=float) for a in (u, v, z))
    return np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=-1)


def project(points: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Project optical-frame points, shape (N, 3), to pixels, shape (N, 2) as ``(u, v)``."""
    P = np.asarray(points, dtype=float)
    return np.stack([K[0, 0] * P[..., 0] / P[..., 2] + K[0, 2], K[1, 1] * P[..., 1] / P[..., 2] + K[1, 2]], axis=-1)


def point_cloud(depth: np.ndarray, K: np.ndarray, mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Back-project the valid-depth pixels (optionally inside ``mask``) to a point cloud.

    Parameters
    ----------
    depth : ndarray, shape (H, W)
        Metres; 0/NaN holes are skipped.
    K : ndarray, shape (3, 3)
    mask : ndarray, shape (H, W), bool, optional

    Returns
    -------
    points : ndarray, shape (N, 3)
        Optical-frame points in metres.
    pixels : ndarray, shape (N, 2), int
        ``(row, column)`` of each point.
    """
    keep = valid_depth(depth)
    if mask is not None:
        keep &= np.asarray(mask, dtype=bool)
    rows, cols = np.nonzero(keep)
    pts = backproject(cols, rows, np.asarray(depth)[rows, cols], K)
    return pts, np.stack([rows, cols], axis=1)


def depth_near(depth: np.ndarray, u: float, v: float, support: np.ndarray, *, radius_px: int = 3) -> float:
    """Robust depth seen near pixel ``(u, v)`` on a support region.

    The median of valid depths of ``support`` pixels in the ``(2 r + 1)²`` window around the
    pixel; if that window holds none, the depth of the nearest valid support pixel.

    Parameters
    ----------
    depth : ndarray, shape (H, W)
    u, v : float
        Pixel coordinates (column, row).
    support : ndarray, shape (H, W), bool
        Pixels allowed to lend their depth (e.g. the object mask).
    radius_px : int

    Returns
    -------
    z : float
        Metres.

    Raises
    ------
    ObjectNotFound
        If no support pixel has a valid depth.
    """
    H, W = depth.shape
    r, c = int(round(v)), int(round(u))
    r0, r1, c0, c1 = max(r - radius_px, 0), min(r + radius_px + 1, H), max(c - radius_px, 0), min(c + radius_px + 1, W)
    win = depth[r0:r1, c0:c1]
    ok = valid_depth(win) & support[r0:r1, c0:c1]
    if ok.any():
        return float(np.median(win[ok]))
    rows, cols = np.nonzero(valid_depth(depth) & support)
    if rows.size == 0:
        raise ObjectNotFound("no pixel of the object has a valid depth")
    k = int(np.argmin((rows - v) ** 2 + (cols - u) ** 2))
    return float(depth[rows[k], cols[k]])
