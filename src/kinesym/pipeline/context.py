"""Context features: the perceived numbers a reach-to-grasp ProMP is conditioned on.

The paper conditions on the 9 perceived object dims (centroid and two grasp points, camera
frame). The ProMP is linear-Gaussian in its context, so what the context *is* decides how
well one ProMP can follow the arm's inverse kinematics. Each set here is a
:class:`ContextFeatures`; :data:`CONTEXTS` lists them by name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kinesym.sim.world import TABLE_TOP_Z

#: Height of the perceived centroid above the table that separates standing from lying objects (m).
STANDING_ABOVE_TABLE_M = 0.035


@dataclass(frozen=True)
class ContextFeatures:
    """A named feature map ``(state9 camera frame, grasp target world (3,), gripper yaw rad) -> (c,)``."""

    names: tuple[str, ...]
    fn: Callable[[np.ndarray, np.ndarray, float], np.ndarray]

    def __call__(self, state9: np.ndarray, target: np.ndarray, yaw: float) -> np.ndarray:
        out = np.asarray(self.fn(state9, target, yaw), float)
        assert out.shape == (len(self.names),)
        return out


def _state9(state9: np.ndarray, target: np.ndarray, yaw: float) -> np.ndarray:
    return state9


def _grasp(state9: np.ndarray, target: np.ndarray, yaw: float) -> np.ndarray:
    return np.array([*target, yaw - np.pi])


def _grasp_yaw2(state9: np.ndarray, target: np.ndarray, yaw: float) -> np.ndarray:
    return np.array([*target, np.sin(2 * yaw), np.cos(2 * yaw)])


def _grasp_flag(state9: np.ndarray, target: np.ndarray, yaw: float) -> np.ndarray:
    return np.array([*target, yaw - np.pi, float(target[2] - TABLE_TOP_Z > STANDING_ABOVE_TABLE_M)])


def hand_context(position: np.ndarray) -> np.ndarray:
    """Context of a reach to a hand: its perceived centroid, world frame (3,)."""
    return np.asarray(position, float).copy()


CONTEXTS: dict[str, ContextFeatures] = {
    "state9": ContextFeatures(tuple(f"obj_{p}_{a}" for p in ("c", "g1", "g2") for a in "xyz"), _state9),
    "grasp": ContextFeatures(("target_x", "target_y", "target_z", "yaw"), _grasp),
    "grasp_yaw2": ContextFeatures(("target_x", "target_y", "target_z", "sin2yaw", "cos2yaw"), _grasp_yaw2),
    "grasp_flag": ContextFeatures(("target_x", "target_y", "target_z", "yaw", "standing"), _grasp_flag),
}

SHOULDER_XY = np.array([0.064, -0.259])


def _polar(state9, target, yaw):
    d = target[:2] - SHOULDER_XY
    phi = np.arctan2(d[1], d[0])
    return np.array([phi, np.hypot(*d), target[2], yaw - np.pi - phi])


def _polar_yaw(state9, target, yaw):
    d = target[:2] - SHOULDER_XY
    phi = np.arctan2(d[1], d[0])
    return np.array([phi, np.hypot(*d), target[2], yaw - np.pi])


def _quad(state9, target, yaw):
    x, y, z = target
    return np.array([x, y, z, yaw - np.pi, x * x, y * y, x * y])


def _polar_quad(state9, target, yaw):
    d = target[:2] - SHOULDER_XY
    phi, r = np.arctan2(d[1], d[0]), np.hypot(*d)
    psi = yaw - np.pi
    return np.array([phi, r, target[2], psi, r * r, phi * r, psi * phi])


CONTEXTS.update({
    "polar": ContextFeatures(("phi", "r", "z", "yaw_rel"), _polar),
    "polar_yaw": ContextFeatures(("phi", "r", "z", "yaw"), _polar_yaw),
    "quad": ContextFeatures(("x", "y", "z", "yaw", "xx", "yy", "xy"), _quad),
    "polar_quad": ContextFeatures(("phi", "r", "z", "yaw", "rr", "phir", "psiphi"), _polar_quad),
})
