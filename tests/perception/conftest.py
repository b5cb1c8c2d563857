"""Real rendered RGB-D frames for the perception tests (PyBullet TinyRenderer, known camera).

A grey table top at z = 0, coloured boxes / cylinders on it, and a chest-like camera looking
down at the table. ``RenderedScene.frame()`` returns the :class:`RGBDFrame` built with
kinesym's own OpenGL → pinhole conversions; the tests check those conversions against
PyBullet's ray caster and segmentation buffer.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
import pybullet as p
import pytest

from kinesym.perception.camera import (
    T_world_camera_from_view_matrix,
    depth_from_opengl_buffer,
    intrinsics_from_projection,
)
from kinesym.types import RGBDFrame

NEAR, FAR, FOV_DEG = 0.05, 3.0, 58.0
EYE, TARGET, UP = (0.2, 0.0, 0.6), (0.65, 0.0, 0.0), (0.0, 0.0, 1.0)

GREEN = (0.1, 0.8, 0.1, 1.0)
RED = (0.85, 0.1, 0.1, 1.0)
BLUE = (0.1, 0.2, 0.9, 1.0)
YELLOW = (0.9, 0.8, 0.1, 1.0)


@dataclass
class RenderedScene:
    """A PyBullet DIRECT world with a table, some coloured bodies and a fixed camera."""

    client: int
    bodies: dict[str, int] = field(default_factory=dict)
    shapes: dict[str, tuple[str, tuple[float, ...]]] = field(default_factory=dict)

    def add_box(self, name: str, half_extents, position, rgba, orientation=(0, 0, 0, 1)) -> int:
        """A static box; ``half_extents`` in metres, ``position`` of its centre."""
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba, physicsClientId=self.client)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half_extents, physicsClientId=self.client)
        body = p.createMultiBody(0, col, vis, position, orientation, physicsClientId=self.client)
        self.bodies[name], self.shapes[name] = body, ("box", tuple(half_extents))
        return body

    def add_cylinder(self, name: str, radius, length, position, rgba, orientation=(0, 0, 0, 1)) -> int:
        """A static cylinder (axis = its local z)."""
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=length, rgbaColor=rgba, physicsClientId=self.client)
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=length, physicsClientId=self.client)
        body = p.createMultiBody(0, col, vis, position, orientation, physicsClientId=self.client)
        self.bodies[name], self.shapes[name] = body, ("cylinder", (radius, length))
        return body

    def pose(self, name: str) -> np.ndarray:
        """World pose (4, 4) of a body."""
        pos, orn = p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=self.client)
        T = np.eye(4)
        T[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        T[:3, 3] = pos
        return T

    def render(self, width: int = 160, height: int = 120) -> tuple[RGBDFrame, np.ndarray]:
        """The frame and PyBullet's segmentation buffer (body id per pixel, -1 = none)."""
        view = p.computeViewMatrix(EYE, TARGET, UP)
        proj = p.computeProjectionMatrixFOV(FOV_DEG, width / height, NEAR, FAR)
        _, _, rgba, depth_buf, seg = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=self.client
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        depth = depth_from_opengl_buffer(np.asarray(depth_buf, float).reshape(height, width), NEAR, FAR)
        frame = RGBDFrame(
            rgb=np.ascontiguousarray(rgba[..., :3]),
            depth=depth,
            K=intrinsics_from_projection(proj, width, height),
            T_world_camera=T_world_camera_from_view_matrix(view),
        )
        return frame, np.asarray(seg, dtype=np.int64).reshape(height, width)

    def ray_hit(self, frame: RGBDFrame, u: float, v: float) -> tuple[int, np.ndarray]:
        """Body id and world point hit by the camera ray through pixel ``(u, v)``."""
        d_cam = np.linalg.solve(frame.K, np.array([u, v, 1.0]))
        R, t = frame.T_world_camera[:3, :3], frame.T_world_camera[:3, 3]
        end = t + R @ (d_cam / np.linalg.norm(d_cam)) * FAR
        hit = p.rayTest(t.tolist(), end.tolist(), physicsClientId=self.client)[0]
        return int(hit[0]), np.asarray(hit[3], float)

    def surface_distance(self, name: str, points_world: np.ndarray) -> np.ndarray:
        """Unsigned distance (metres) of world points to the surface of body ``name``."""
        T = self.pose(name)
        local = (np.asarray(points_world, float) - T[:3, 3]) @ T[:3, :3]
        kind, dims = self.shapes[name]
        if kind == "box":
            q = np.abs(local) - np.asarray(dims)
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
            inside = np.minimum(np.max(q, axis=-1), 0.0)
            return np.abs(outside + inside)
        radius, length = dims
        q = np.stack([np.linalg.norm(local[..., :2], axis=-1) - radius, np.abs(local[..., 2]) - length / 2], axis=-1)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        return np.abs(outside + np.minimum(np.max(q, axis=-1), 0.0))


def _new_scene() -> RenderedScene:
    client = p.connect(p.DIRECT)
    scene = RenderedScene(client)
    scene.add_box("table", (1.0, 1.0, 0.01), (0.6, 0.0, -0.01), (0.55, 0.55, 0.55, 1.0))
    return scene


def build_two_object_scene() -> RenderedScene:
    """A standing green box and a lying red cylinder on the table."""
    scene = _new_scene()
    scene.add_box("green_box", (0.025, 0.035, 0.05), (0.62, 0.08, 0.05), GREEN, p.getQuaternionFromEuler((0, 0, 0.4)))
    scene.add_cylinder("red_cyl", 0.025, 0.12, (0.58, -0.12, 0.025), RED, p.getQuaternionFromEuler((np.pi / 2, 0, 0.3)))
    return scene


@pytest.fixture(scope="module")
def two_object_scene() -> Iterator[RenderedScene]:
    scene = build_two_object_scene()
    yield scene
    p.disconnect(scene.client)


#: An asymmetric yellow object as (kind, dims, centre, euler xyz) parts in its own frame:
#: a bar, an upright at one end, and a cylinder sticking out sideways at the other.
COMPOUND_PARTS = (
    ("box", (0.06, 0.02, 0.02), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ("box", (0.02, 0.02, 0.05), (-0.04, 0.0, 0.07), (0.0, 0.0, 0.0)),
    ("cylinder", (0.015, 0.09), (0.04, 0.055, 0.0), (np.pi / 2, 0.0, 0.0)),
)


def _part_frame(centre, euler) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(p.getMatrixFromQuaternion(p.getQuaternionFromEuler(euler))).reshape(3, 3)
    T[:3, 3] = centre
    return T


def _inside(kind, dims, local, tol=1e-4) -> np.ndarray:
    if kind == "box":
        return np.all(np.abs(local) < np.asarray(dims) - tol, axis=1)
    r, length = dims
    return (np.linalg.norm(local[:, :2], axis=1) < r - tol) & (np.abs(local[:, 2]) < length / 2 - tol)


def sample_compound(n: int, seed: int = 0) -> np.ndarray:
    """About ``n`` points on the outer surface of :data:`COMPOUND_PARTS`, shape (n', 3), object frame."""
    rng = np.random.default_rng(seed)
    clouds = []
    for kind, dims, centre, euler in COMPOUND_PARTS:
        if kind == "box":
            he = np.asarray(dims)
            areas = np.array([he[1] * he[2], he[0] * he[2], he[0] * he[1]])
            axis = rng.choice(3, n, p=areas / areas.sum())
            local = rng.uniform(-1, 1, (n, 3))
            local[np.arange(n), axis] = rng.choice([-1.0, 1.0], n)
            local *= he
        else:
            r, length = dims
            side = rng.random(n) < (2 * np.pi * r * length) / (2 * np.pi * r * length + 2 * np.pi * r * r)
            phi = rng.uniform(0, 2 * np.pi, n)
            rad = np.where(side, r, r * np.sqrt(rng.random(n)))
            z = np.where(side, rng.uniform(-length / 2, length / 2, n), rng.choice([-length / 2, length / 2], n))
            local = np.stack([rad * np.cos(phi), rad * np.sin(phi), z], axis=1)
        T = _part_frame(centre, euler)
        clouds.append(local @ T[:3, :3].T + T[:3, 3])
    pts = np.vstack(clouds)
    keep = np.ones(len(pts), dtype=bool)
    for kind, dims, centre, euler in COMPOUND_PARTS:
        T = _part_frame(centre, euler)
        keep &= ~_inside(kind, dims, (pts - T[:3, 3]) @ T[:3, :3])
    pts = pts[keep]
    return pts[rng.permutation(len(pts))[:n]]


def build_compound_scene() -> RenderedScene:
    """The asymmetric yellow compound object, turned, on the table, plus a green box."""
    scene = _new_scene()
    kw = dict(
        shapeTypes=[p.GEOM_BOX if k == "box" else p.GEOM_CYLINDER for k, *_ in COMPOUND_PARTS],
        halfExtents=[list(d) if k == "box" else [0, 0, 0] for k, d, *_ in COMPOUND_PARTS],
        radii=[d[0] if k == "cylinder" else 0 for k, d, *_ in COMPOUND_PARTS],
        lengths=[d[1] if k == "cylinder" else 0 for k, d, *_ in COMPOUND_PARTS],
    )
    pos = [list(c) for _, _, c, _ in COMPOUND_PARTS]
    orn = [p.getQuaternionFromEuler(e) for *_, e in COMPOUND_PARTS]
    vis = p.createVisualShapeArray(rgbaColors=[YELLOW] * len(COMPOUND_PARTS), visualFramePositions=pos,
                                   visualFrameOrientations=orn, physicsClientId=scene.client, **kw)
    col = p.createCollisionShapeArray(collisionFramePositions=pos, collisionFrameOrientations=orn,
                                      physicsClientId=scene.client, **kw)
    body = p.createMultiBody(0, col, vis, (0.62, 0.0, 0.02), p.getQuaternionFromEuler((0, 0, 2.2)),
                             physicsClientId=scene.client)
    scene.bodies["compound"] = body
    scene.add_box("green_box", (0.03, 0.03, 0.03), (0.55, -0.22, 0.03), GREEN)
    return scene


@pytest.fixture(scope="module")
def compound_scene() -> Iterator[RenderedScene]:
    scene = build_compound_scene()
    yield scene
    p.disconnect(scene.client)


@pytest.fixture(scope="session")
def camera_setup() -> dict[str, object]:
    """The camera constants every rendered frame uses (importlib mode: tests cannot import conftest)."""
    return {"near": NEAR, "far": FAR, "fov_deg": FOV_DEG, "eye": EYE, "target": TARGET, "up": UP}


@pytest.fixture(scope="session")
def compound_model() -> np.ndarray:
    """5 000 surface points of the compound object in its own frame."""
    return sample_compound(5000)
