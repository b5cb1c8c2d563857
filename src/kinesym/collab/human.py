"""The human partner's own option in the tabletop domain: pass the object nearest to them.

The robot does not control this option; it asks for help and *observes* the effect with its
camera. The partner acts on the world (this module reads object poses, as a person sees
the table); the robot's state still comes only from its perception
(:mod:`kinesym.collab.state`).

Behaviour: among the objects standing on the far side of the table (beyond the arm's
workspace, beyond its spec's ``reach_x``), the partner takes the one nearest to their body
(:data:`HUMAN_BODY_XY`), carries it over the table and stands it on a free spot of the
robot's near zone, then returns the hand to the handover point. The hand is the scene's
orange glove, moved kinematically along minimum-jerk segments; the object follows it
through a fixed constraint whose pivot is moved every step (so it collides on the way).
Takes about 3.5 s of simulated time.
"""

from __future__ import annotations

import random

import numpy as np
import pybullet as p

from kinesym.collab.tasks import NEAR_X, NEAR_Y
from kinesym.sim.collab_scene import GLOVE_OFFSET, OBJECT_HEIGHT_M, CollabScene
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.world import TABLE_TOP_Z

#: Where the partner stands (world x, y; m).
HUMAN_BODY_XY = (1.35, -0.30)
#: Height of the carried object's centre above the table while moving (m).
CARRY_CLEARANCE_M = 0.16
#: Free spots keep this distance from every other object (m).
MIN_SEPARATION_M = 0.08
SEGMENT_S = 0.45


def far_objects(scene: CollabScene) -> list[str]:
    """Colours of the objects standing beyond the arm's reach, nearest to the partner first."""
    out = []
    for c in scene.colors:
        pos = scene.object_position(c)
        if pos[0] > scene.spec.reach_x[1] and pos[2] < TABLE_TOP_Z + OBJECT_HEIGHT_M:
            out.append((float(np.hypot(pos[0] - HUMAN_BODY_XY[0], pos[1] - HUMAN_BODY_XY[1])), c))
    return [c for _, c in sorted(out)]


def free_spot(scene: CollabScene, rng: random.Random, exclude: str | None = None) -> np.ndarray:
    """A uniformly drawn near-zone point (x, y) at least :data:`MIN_SEPARATION_M` from other objects.

    The near zone is the tabletop domain's (:data:`kinesym.collab.tasks.NEAR_X`, ``NEAR_Y``).
    """
    others = [scene.object_position(c)[:2] for c in scene.colors if c != exclude]
    xy = np.zeros(2)
    for _ in range(200):
        xy = np.array([rng.uniform(*NEAR_X), rng.uniform(*NEAR_Y)])
        if all(np.linalg.norm(xy - q) >= MIN_SEPARATION_M for q in others):
            break
    return xy


def human_passes_nearest(scene: CollabScene, rng: random.Random) -> tuple[str | None, float]:
    """Run the partner's option; returns (colour passed or None, simulated seconds)."""
    far = far_objects(scene)
    if not far or scene.hand.holding is not None:
        return None, 0.0
    color = far[0]
    client, world = scene.world.client, scene.world
    body = scene.body(color)
    start, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    start = np.array(start)
    target_xy = free_spot(scene, rng, exclude=color)
    rest_z = TABLE_TOP_Z + OBJECT_HEIGHT_M / 2 + 0.004
    high = TABLE_TOP_Z + OBJECT_HEIGHT_M / 2 + CARRY_CLEARANCE_M
    offset = np.asarray(GLOVE_OFFSET, float)
    glove = scene.hand.glove
    home = np.asarray(scene.hand.point, float) + offset
    scene.hand.accepting = False
    t0 = world.time_s

    def move_glove(a: np.ndarray, b: np.ndarray, carry: int | None) -> None:
        n = max(2, int(round(SEGMENT_S / world.dt)))
        for s in min_jerk(np.linspace(0.0, 1.0, n)[1:]):
            x = a + s * (b - a)
            p.resetBasePositionAndOrientation(glove, x.tolist(), [0, 0, 0, 1], physicsClientId=client)
            if carry is not None:
                p.changeConstraint(carry, jointChildPivot=(x - offset).tolist(), jointChildFrameOrientation=orn,
                                   maxForce=80.0, physicsClientId=client)
            scene.step(1)

    try:
        grasp_at = start + offset
        move_glove(home, grasp_at + [0, 0, CARRY_CLEARANCE_M], None)
        move_glove(grasp_at + [0, 0, CARRY_CLEARANCE_M], grasp_at, None)
        cid = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], start.tolist(),
                                 childFrameOrientation=orn, physicsClientId=client)
        p.changeConstraint(cid, maxForce=80.0, physicsClientId=client)
        lifted = np.array([start[0], start[1], high]) + offset
        above = np.array([target_xy[0], target_xy[1], high]) + offset
        down = np.array([target_xy[0], target_xy[1], rest_z]) + offset
        move_glove(grasp_at, lifted, cid)
        move_glove(lifted, above, cid)
        move_glove(above, down, cid)
        p.removeConstraint(cid, physicsClientId=client)
        move_glove(down, down + [0.06, 0, 0.10], None)
        move_glove(down + [0.06, 0, 0.10], home, None)
        scene.step(int(round(0.3 / world.dt)))
    finally:
        p.resetBasePositionAndOrientation(glove, home.tolist(), [0, 0, 0, 1], physicsClientId=client)
        scene.hand.accepting = True
    return color, world.time_s - t0
