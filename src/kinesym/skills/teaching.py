"""The teacher's side of teaching: where demonstrations happen and how the teacher's hand moves.

* :func:`design_point` — a space-filling design over a context box (corners first), so a
  few demonstrations span the region a linear-Gaussian ProMP has to cover;
* :func:`demo_layout` — a layout with the demonstrated object at a design point and the
  others out of the way on the far side;
* :func:`approach_move`, :func:`vertical_move`, :func:`home_move` — the Cartesian segments of
  the teacher's scripts (turned into joints by IK in :mod:`kinesym.skills.motion`; IK is
  used only by the teacher);
* :func:`put_in_gripper` — the teacher hands the robot an object (set-up of place and give).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pybullet as p

from kinesym.sim.collab_scene import FAR_X, FAR_Y, OBJECT_HEIGHT_M, Carry, Layout, ObjectLayout
from kinesym.sim.teacher import reach_path
from kinesym.skills.motion import Move

#: The teacher's variation between demonstrations: final approach length and rise of the path's
#: first control point (ranges, m), half-width of the via-point jitter (m). A careful teacher:
#: variation the context does not explain blurs what a few demonstrations teach.
TEACHER_APPROACH_M = (0.075, 0.09)
TEACHER_LIFT_M = (0.03, 0.06)
TEACHER_VIA_M = 0.01
#: Duration of each script part at speed 1 (s).
DURATIONS = {"reach": 2.4, "close": 0.6, "open": 0.4, "wait": 0.4, "lift": 0.7, "home": 1.8}


def design_point(index: int, lo: Sequence[float], hi: Sequence[float]) -> np.ndarray:
    """The ``index``-th point of a space-filling teaching design over the box ``[lo, hi]``.

    First the box's corners (a linear-Gaussian ProMP interpolates well and extrapolates
    badly, so the demonstrations should span the region), then its centre, then a Halton
    sequence (bases 2, 3, 5).
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    d = lo.size
    corners = [np.array([(k >> j) & 1 for j in range(d)], float) for k in range(2**d)]
    # Opposite corners alternate so a few demonstrations already span the box.
    order = sorted(range(2**d), key=lambda k: (bin(k).count("1") % 2, k))
    seq = [corners[k] for k in order] + [np.full(d, 0.5)]
    if index < len(seq):
        u = seq[index]
    else:
        u = np.array([_halton(index - len(seq) + 1, b) for b in (2, 3, 5)[:d]])
    return lo + u * (hi - lo)


def _halton(i: int, base: int) -> float:
    f, r = 1.0, 0.0
    while i > 0:
        f /= base
        r += f * (i % base)
        i //= base
    return r


def demo_layout(seed: int, index: int, *, target_xy: np.ndarray | None = None, hand: np.ndarray | None = None,
                shape: str | None = None) -> tuple[Layout, str]:
    """A teaching layout: the demonstrated object (of ``shape``) at ``target_xy``, the others far away.

    Returns the layout and the demonstrated object's colour.
    """
    base = Layout.random(seed, n_far=0)
    objs = list(base.objects)
    k = next((i for i, o in enumerate(objs) if o.shape == shape), index % len(objs))
    rng = np.random.default_rng([seed, 7])
    for i, o in enumerate(objs):
        if i == k:
            if target_xy is not None:
                objs[i] = ObjectLayout(o.color, o.shape, float(target_xy[0]), float(target_xy[1]), o.yaw)
        else:
            far_y = FAR_Y[0] + (FAR_Y[1] - FAR_Y[0]) * (0.15 + 0.7 * (i > k))
            objs[i] = ObjectLayout(o.color, o.shape, float(rng.uniform(*FAR_X)), far_y, o.yaw)
    layout = Layout(tuple(objs), hand=base.hand if hand is None else tuple(hand), seed=seed)
    return layout, objs[k].color


def home_move(scene, start: np.ndarray, speed: float, rng: np.random.Generator | None) -> Move:
    """Rise and swing back to the scene's robot's ready pose (jittered by ±3 cm for the teacher)."""
    world = scene.world
    goal = np.asarray(world.ready_position, float)
    if rng is not None:
        goal = goal + rng.uniform(-0.03, 0.03, size=3)
    c1 = start + np.array([0.0, 0.0, 0.10])
    c2 = goal + np.array([0.15, 0.10, 0.0])
    s = np.linspace(0.0, 1.0, 60)[:, None]
    pts = (1 - s) ** 3 * start + 3 * (1 - s) ** 2 * s * c1 + 3 * (1 - s) * s**2 * c2 + s**3 * goal
    return Move(pts, world.ready_yaw, DURATIONS["home"] * speed)


def approach_move(start: np.ndarray, target: np.ndarray, yaw: float, speed: float, rng: np.random.Generator) -> Move:
    """The teacher's reach: a jittered Bézier to above the target, then straight down onto it."""
    lo, hi = TEACHER_APPROACH_M
    pts, _, pre = reach_path(start, target, np.array([0.0, 0.0, -1.0]), approach_m=float(rng.uniform(lo, hi)),
                             lift_m=float(rng.uniform(*TEACHER_LIFT_M)),
                             via_offset=rng.uniform(-TEACHER_VIA_M, TEACHER_VIA_M, size=3), n=200)
    return Move(pts, float(yaw), DURATIONS["reach"] * speed, turn=pre)


def vertical_move(start: np.ndarray, dz: float, yaw: float, duration_s: float) -> Move:
    return Move(np.array([start, start + np.array([0.0, 0.0, dz])]), float(yaw), duration_s)



def put_in_gripper(scene, color: str, *, grasp_height_m: float = 0.065, start: np.ndarray | None = None) -> None:
    """Hand the ``color`` object to the robot: arm at ``start`` (default its ready pose), object
    standing in the gripper with its base ``grasp_height_m`` below the grasp point, faces along
    the fingers, fingers closed on it; the robot's belief ``scene.carry`` is set.

    The teacher's set-up for place and give demonstrations (and for tests of those skills).

    Raises
    ------
    NotStarted
        If the fingers do not close on the object.
    """
    from kinesym.skills.kinds import NotStarted

    world = scene.world
    robot, c = world.robot, world.client
    goal = np.asarray(world.ready_position if start is None else start, float)
    robot.reset_arm(robot.ik(goal, robot.top_down(world.ready_yaw), seed=world.ready_q))
    grasp, R = robot.grasp_pose()
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    centre = grasp - np.array([0.0, 0.0, grasp_height_m - OBJECT_HEIGHT_M / 2])
    p.resetBasePositionAndOrientation(scene.body(color), centre.tolist(), p.getQuaternionFromEuler([0, 0, yaw]),
                                      physicsClientId=c)
    p.resetBaseVelocity(scene.body(color), [0, 0, 0], [0, 0, 0], physicsClientId=c)
    scene.command_gripper(0.0)
    scene.step(int(0.4 / scene.world.dt))
    if not all(scene.finger_contacts(color)):
        raise NotStarted("could not put the object into the gripper")
    scene.carry = Carry(color, float(grasp_height_m))
