"""A Kinect-2-like RGB-D camera on the robot's chest (or head), rendered with PyBullet's TinyRenderer.

The mount (eye, target, field of view) is the robot spec's (:meth:`ChestCamera.for_robot`), or
given explicitly; there is no default mount.

The depth is *registered* to the colour image (same pixel grid, same intrinsics), as the
Kinect SDK's registration delivers it. Intrinsics use the Kinect v2 depth camera's
horizontal field of view (70.6°) with square pixels at any requested resolution; the
sensor's working range (0.5–4.5 m) turns nearer or farther returns into holes, and
optional depth noise grows with z² as for time-of-flight sensors. Camera maths (OpenGL
depth buffer → metres, view matrix → optical-frame pose, projection → K) come from
:mod:`kinesym.perception.camera`.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError
from kinesym.perception.camera import (
    T_world_camera_from_view_matrix,
    depth_from_opengl_buffer,
    intrinsics_from_projection,
)
from kinesym.robots import KINECT_V2_HFOV_DEG, RobotSpec, get_robot_spec
from kinesym.types import RGBDFrame

#: Kinect v2 depth camera: horizontal field of view (deg) and working range (m).
KINECT_HFOV_DEG = KINECT_V2_HFOV_DEG
KINECT_RANGE_M = (0.5, 4.5)


class ChestCamera:
    """A pinhole RGB-D camera fixed on the robot's chest.

    Parameters
    ----------
    width, height : int
        Image size in pixels (the Kinect's colour stream is 1920×1080; small frames keep
        TinyRenderer fast: 320×240 renders in ~80 ms, 640×480 in ~140 ms).
    eye, target : array, shape (3,)
        Camera position and the point on its optical axis (world frame, m); a robot's mount is
        :meth:`for_robot`.
    hfov_deg : float
        Horizontal field of view.
    depth_noise : float
        Standard deviation of multiplicative depth noise per metre² (σ = depth_noise z²).
    seed : int
        Seed of the noise.

    Attributes
    ----------
    K : ndarray, shape (3, 3)
    T_world_camera : ndarray, shape (4, 4)
    """

    def __init__(
        self,
        width: int = 320,
        height: int = 240,
        *,
        eye: tuple[float, float, float],
        target: tuple[float, float, float],
        hfov_deg: float = KINECT_HFOV_DEG,
        near: float = 0.05,
        far: float = 6.0,
        depth_noise: float = 0.0,
        seed: int = 0,
    ) -> None:
        if not (16 <= width <= 2048 and 16 <= height <= 2048):
            raise InvalidParameterError(f"camera size must be within 16..2048 pixels, got {width}x{height}")
        if not 10.0 < hfov_deg < 150.0:
            raise InvalidParameterError(f"hfov_deg must be in (10, 150), got {hfov_deg}")
        if not (isinstance(seed, int | np.integer) and seed >= 0):
            raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
        if depth_noise < 0:
            raise InvalidParameterError(f"depth_noise must be >= 0, got {depth_noise}")
        self.width, self.height = int(width), int(height)
        vfov = np.degrees(2 * np.arctan(np.tan(np.radians(hfov_deg) / 2) * height / width))
        self.near, self.far = float(near), float(far)
        self._view = p.computeViewMatrix(list(eye), list(target), [0, 0, 1])
        self._proj = p.computeProjectionMatrixFOV(float(vfov), width / height, self.near, self.far)
        self.K = intrinsics_from_projection(self._proj, self.width, self.height, renderer="tiny")
        self.T_world_camera = T_world_camera_from_view_matrix(self._view)
        self.depth_noise = float(depth_noise)
        self._rng = np.random.default_rng(seed)

    @classmethod
    def for_robot(cls, robot: RobotSpec | str, width: int = 320, height: int = 240, **kwargs) -> ChestCamera:
        """The camera on ``robot``'s mount (its spec's ``camera_eye``, ``camera_target``, ``camera_hfov_deg``).

        ``kwargs`` are the other parameters (``depth_noise``, ``seed``, ``near``, ``far``).
        """
        spec = get_robot_spec(robot)
        return cls(width, height, eye=spec.camera_eye, target=spec.camera_target, hfov_deg=spec.camera_hfov_deg,
                   **kwargs)

    def render(self, client: int, *, segmentation: bool = False) -> RGBDFrame | tuple[RGBDFrame, np.ndarray]:
        """Render one registered RGB-D frame.

        Parameters
        ----------
        client : int
            PyBullet client id.
        segmentation : bool
            Also return the body-id image (ground truth, for tests).

        Returns
        -------
        frame : RGBDFrame
            ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres with 0 = hole.
        seg : ndarray, shape (H, W), int
            Only if ``segmentation``: body id per pixel (−1 = background).
        """
        flags = 0 if segmentation else p.ER_NO_SEGMENTATION_MASK
        _, _, rgba, depth_buf, seg = p.getCameraImage(
            self.width, self.height, viewMatrix=self._view, projectionMatrix=self._proj,
            renderer=p.ER_TINY_RENDERER, flags=flags, physicsClientId=client,
        )
        frame = self.frame_from_buffers(np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4),
                                        np.asarray(depth_buf, dtype=np.float64).reshape(self.height, self.width))
        if segmentation:
            seg_img = np.asarray(seg, dtype=np.int64).reshape(self.height, self.width)
            seg_img = np.where(seg_img < 0, -1, seg_img & ((1 << 24) - 1))
            return frame, seg_img
        return frame

    def frame_from_buffers(self, rgba: np.ndarray, depth_buffer: np.ndarray) -> RGBDFrame:
        """The frame of a rendered colour image (H, W, 4) uint8 and OpenGL depth buffer (H, W) in [0, 1]:
        depth in metres, the sensor's noise (if any) added, returns outside its range made holes."""
        rgb = np.ascontiguousarray(rgba[:, :, :3])
        depth = depth_from_opengl_buffer(depth_buffer, self.near, self.far)
        if self.depth_noise > 0:
            depth = depth + (self.depth_noise * depth**2 * self._rng.standard_normal(depth.shape)).astype(np.float32)
        depth[(depth < KINECT_RANGE_M[0]) | (depth > KINECT_RANGE_M[1])] = 0.0
        return RGBDFrame(rgb=rgb, depth=depth.astype(np.float32), K=self.K, T_world_camera=self.T_world_camera)


class CachedCamera:
    """A :class:`ChestCamera` that renders only when the world has changed since its last frame.

    The robot looks (``render``) before every skill and after every option; between the two
    nothing moves, so the second look returns the same frame without drawing it again. "Changed"
    is :func:`kinesym.sim.world.pose_key` (body ids, base poses, joint angles): a reused frame is
    exactly the image a new render would give. Segmentation renders are never cached.

    Attributes
    ----------
    camera : ChestCamera
    renders, reuses : int
        Frames drawn and frames reused (for profiles).
    """

    def __init__(self, camera: ChestCamera) -> None:
        self.camera = camera
        self._key: bytes | None = None
        self._frame: RGBDFrame | None = None
        self.renders = self.reuses = 0

    def __getattr__(self, name: str):  # width, height, K, T_world_camera, ... of the camera
        if name == "camera":
            raise AttributeError(name)
        return getattr(self.camera, name)

    def forget(self) -> None:
        """Render anew at the next look (and let a camera it wraps forget too: a new episode)."""
        self._key, self._frame = None, None
        forget = getattr(self.camera, "forget", None)
        if forget is not None:
            forget()

    def render(self, client: int, *, segmentation: bool = False) -> RGBDFrame | tuple[RGBDFrame, np.ndarray]:
        """:meth:`ChestCamera.render`, or the last frame if :func:`pose_key` is unchanged."""
        from kinesym.sim.world import pose_key

        if segmentation or self.camera.depth_noise > 0:  # noise draws a new sample every frame
            return self.camera.render(client, segmentation=segmentation)
        key = pose_key(client)
        if key == self._key and self._frame is not None:
            self.reuses += 1
            return self._frame
        frame = self.camera.render(client)
        for image in (frame.rgb, frame.depth):
            image.setflags(write=False)  # shared by every look that reuses it
        self._frame, self._key = frame, key
        self.renders += 1
        return self._frame
