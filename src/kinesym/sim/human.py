"""A simulated human partner: example-robot-data's human model with a coloured glove.

The body is the Gepetto team's ``human_description`` model (example-robot-data, BSD-2-Clause;
36 revolute joints, ~1.6 m). Its own frame is y-up with the pelvis at the origin, so the base
is turned +90° about x (then yawed to face the table) and raised until the feet touch the
floor. The URDF has no collision geometry; :func:`human_urdf` writes a copy whose collision
shapes are the visual meshes (PyBullet uses their convex hulls), so the robot–human distance
is measured against the body's own shape.

The right arm is driven *kinematically*: :meth:`Human.set_hand` solves IK for the hand
(clavicle, shoulder, elbow and wrist joints; the spine may bend a little) and resets the
joint states; position motors with a large force hold every joint between updates. The
right hand is recoloured :data:`GLOVE_COLOR` (a pure orange no object uses) so the chest
camera's colour segmentation finds it; the rest of the body is a desaturated grey that no
colour preset matches.

Grasping: :meth:`Human.grasp` creates a constraint only if the glove touches the object
(PyBullet contact or closest distance <= :data:`TOUCH_M`); the constraint keeps the object's
world orientation and its offset from the palm point while the hand moves (people keep a
handed-over object upright), and :meth:`Human.release` removes it.

:class:`HandMotion` is a human-like seeded hand path (:mod:`kinesym.sim.hand_motion`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, SimulationError, UnreachableTarget
from kinesym.sim._quiet import quiet_fd
from kinesym.sim.hand_motion import HandMotion, sample_hand_motion
from kinesym.sim.human_urdf import human_urdf
from kinesym.sim.world import FLOOR_Z, TABLE_X, TABLE_Y, World

__all__ = ["GLOVE_COLOR", "HandMotion", "Human", "HumanPlacementError", "human_urdf", "sample_hand_motion"]

#: Colour of the glove on the human's right hand (a key of :data:`kinesym.sim.world.COLORS`).
GLOVE_COLOR = "orange"
GLOVE_RGBA = (1.0, 0.45, 0.0, 1.0)
#: Body colour: a light grey with saturation ~0.1, outside every HSV colour preset.
BODY_RGBA = (0.62, 0.60, 0.58, 1.0)
#: Distance at which the glove counts as touching an object (m).
TOUCH_M = 0.004
#: How far a closing hand pulls the object into the glove's surface (m), so they stay in contact.
GRIP_SQUEEZE_M = 0.002
#: Palm point in the ``right_hand`` link frame (m): the centre of the hand mesh's bounding box.
PALM_OFFSET = (0.0095, -0.0705, 0.0)
#: Joints the arm IK drives (spine a little, then clavicle, shoulder, elbow, wrist).
ARM_JOINTS = ("middle_lumbar_Z", "middle_lumbar_X", "middle_thoracic_Z", "middle_thoracic_X", "middle_thoracic_Y",
              "right_clavicle_joint_X", "right_shoulder_Z", "right_shoulder_X", "right_shoulder_Y",
              "right_elbow_Z", "right_elbow_Y", "right_wrist_Z", "right_wrist_X")
HAND_LINK = "right_hand"
#: The spine joints bend at most this far (rad) when reaching: a person leans, but not over the table.
SPINE_LIMIT_RAD = 0.25
#: Height of the pelvis above the floor with the feet on it (m), measured on the model.
PELVIS_HEIGHT_M = 0.98
#: The base must stand this far outside the table's edge, and not farther than
#: :data:`MAX_TABLE_GAP_M` from it (the arm must reach over the table).
MIN_TABLE_GAP_M = 0.08
MAX_TABLE_GAP_M = 0.40
#: Default stance: across the table from Baxter, facing it (world frame, m and rad).
DEFAULT_POSITION = (1.24, -0.25)
DEFAULT_YAW = float(np.pi)

class HumanPlacementError(InvalidParameterError):
    """The human would stand inside the table or the robot, or too far away to hand anything over."""


def _table_gap(x: float, y: float) -> float:
    """Horizontal distance of (x, y) from the table's footprint (0 inside), m."""
    dx = max(TABLE_X[0] - x, 0.0, x - TABLE_X[1])
    dy = max(TABLE_Y[0] - y, 0.0, y - TABLE_Y[1])
    return float(np.hypot(dx, dy))


class Human:
    """The partner standing at the table, right hand gloved, arm driven by IK.

    Parameters
    ----------
    world : World
    position : (float, float)
        Pelvis position on the floor plan, world frame (m). Default across the table.
    yaw : float
        Facing direction (rad, 0 = +x); default faces the robot (π).

    Attributes
    ----------
    body : int
        PyBullet body id.
    hand_link : int
        Link index of the right hand (the glove).
    holding : int or None
        Body id of the object in the hand.

    Raises
    ------
    HumanPlacementError
        If the stance is not outside the table within :data:`MAX_TABLE_GAP_M` of its edge,
        or it is within 0.6 m of the robot's base.
    """

    def __init__(self, world: World, *, position: tuple[float, float] = DEFAULT_POSITION,
                 yaw: float = DEFAULT_YAW) -> None:
        try:
            x, y, yaw = float(position[0]), float(position[1]), float(yaw)
        except (TypeError, ValueError, IndexError):
            raise HumanPlacementError(f"position must be (x, y) in metres and yaw a number, got {position!r}, {yaw!r}") from None
        if not all(np.isfinite([x, y, yaw])):
            raise HumanPlacementError(f"position and yaw must be finite, got ({x}, {y}), {yaw}")
        gap = _table_gap(x, y)
        if not MIN_TABLE_GAP_M <= gap <= MAX_TABLE_GAP_M or np.hypot(x, y) < 0.6:
            raise HumanPlacementError(
                f"the human at ({x:.2f}, {y:.2f}) is outside the workspace: it must stand "
                f"{MIN_TABLE_GAP_M:.2f}..{MAX_TABLE_GAP_M:.2f} m from the table's edge (gap {gap:.2f} m) "
                "and >= 0.6 m from the robot")
        self.world, self.client = world, world.client
        self.position, self.yaw = (x, y), yaw
        with quiet_fd("stdout"):
            self.body = p.loadURDF(str(human_urdf()), basePosition=[x, y, FLOOR_Z + PELVIS_HEIGHT_M],
                                   baseOrientation=p.getQuaternionFromEuler([np.pi / 2, 0.0, yaw]),
                                   useFixedBase=True, physicsClientId=self.client)
        names = {p.getJointInfo(self.body, j, physicsClientId=self.client)[1].decode(): j
                 for j in range(p.getNumJoints(self.body, physicsClientId=self.client))}
        self.n_joints = len(names)
        self.arm = [names[n] for n in ARM_JOINTS]
        self._zero_velocities = [[0.0] for _ in self.arm]
        self.hand_link = names["right_wrist_X"]  # the joint's child link is right_hand
        info = [p.getJointInfo(self.body, j, physicsClientId=self.client) for j in range(self.n_joints)]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        spine = np.array([i[1].decode().startswith("middle") for i in info])
        self.lower[spine] = np.maximum(self.lower[spine], -SPINE_LIMIT_RAD)
        self.upper[spine] = np.minimum(self.upper[spine], SPINE_LIMIT_RAD)
        self._damping = [0.5 if s else 0.05 for s in spine]
        self.q = np.zeros(self.n_joints)
        self._holding: int | None = None
        self._constraint: int | None = None
        self._grip_offset = np.zeros(3)
        self._grip_orn = (0.0, 0.0, 0.0, 1.0)
        for link in range(-1, self.n_joints):
            rgba = GLOVE_RGBA if link == self.hand_link else BODY_RGBA
            p.changeVisualShape(self.body, link, rgbaColor=list(rgba), physicsClientId=self.client)
            for static in (world.table, world.floor):
                p.setCollisionFilterPair(self.body, static, link, -1, 0, physicsClientId=self.client)
        self.rest_hand = self.hand_position()
        self.hold()

    # --- state -------------------------------------------------------------------------

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) of the palm point and rotation (3, 3) of the hand link."""
        s = p.getLinkState(self.body, self.hand_link, computeForwardKinematics=True, physicsClientId=self.client)
        R = np.array(p.getMatrixFromQuaternion(s[5])).reshape(3, 3)
        return np.array(s[4]) + R @ np.array(PALM_OFFSET), R

    def hand_position(self) -> np.ndarray:
        """World position of the palm point, shape (3,) (m)."""
        return self.hand_pose()[0]

    def shoulder_position(self) -> np.ndarray:
        """World position of the right shoulder joint, shape (3,) (m)."""
        link = self.arm[ARM_JOINTS.index("right_shoulder_Z")]
        return np.array(p.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=self.client)[4])

    # --- kinematics --------------------------------------------------------------------

    def ik(self, target: np.ndarray, *, tol_m: float = 0.005, rounds: int = 12) -> np.ndarray:
        """All joint values (n_joints,) that put the palm point at ``target``; state unchanged.

        Raises
        ------
        UnreachableTarget
            If no configuration within the joint limits gets within ``tol_m``.
        """
        goal = np.asarray(target, dtype=float)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise InvalidParameterError(f"hand target must be 3 finite numbers (m), got {target!r}")
        saved = self.q.copy()
        best, q = np.inf, self.q.copy()
        try:
            for _ in range(rounds):
                _, R = self.hand_pose()
                wrist = goal - R @ np.array(PALM_OFFSET)
                sol = p.calculateInverseKinematics(self.body, self.hand_link, wrist.tolist(),
                                                   lowerLimits=self.lower.tolist(), upperLimits=self.upper.tolist(),
                                                   jointRanges=(self.upper - self.lower).tolist(),
                                                   restPoses=self.q.tolist(), jointDamping=self._damping,
                                                   maxNumIterations=60, residualThreshold=1e-5,
                                                   physicsClientId=self.client)
                cand = self.q.copy()
                cand[self.arm] = np.clip(np.asarray(sol)[self.arm], self.lower[self.arm], self.upper[self.arm])
                self._reset(cand)
                err = float(np.linalg.norm(self.hand_position() - goal))
                if err < best:
                    best, q = err, cand
                if err < tol_m * 0.2:
                    break
        finally:
            self._reset(saved)
        if best > tol_m:
            raise UnreachableTarget(f"the human's hand cannot reach {np.round(goal, 3).tolist()} "
                                    f"(best {100 * best:.1f} cm away)")
        return q

    def set_hand(self, target: np.ndarray, *, tol_m: float = 0.005) -> float:
        """Move the hand kinematically to ``target`` (IK, reset, hold); returns the error (m)."""
        q = self.ik(target, tol_m=tol_m)
        self._reset(q)
        self.hold()
        self._drag()
        return float(np.linalg.norm(self.hand_position() - np.asarray(target, float)))

    def reach_toward(self, target: np.ndarray, *, tol_m: float = 0.005) -> np.ndarray:
        """Put the hand at ``target`` or, if the arm cannot, as far along the line to it as it can.

        Returns the palm position reached (3,) (bisection on the fraction of the way, 1 mm).
        """
        goal = np.asarray(target, dtype=float)
        start = self.hand_position()
        if self.reachable(goal, tol_m=tol_m):
            self.set_hand(goal, tol_m=tol_m)
            return self.hand_position()
        lo, hi = 0.0, 1.0
        while (hi - lo) * np.linalg.norm(goal - start) > 1e-3:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.reachable(start + mid * (goal - start), tol_m=tol_m) else (lo, mid)
        if lo > 0.0:
            self.set_hand(start + lo * (goal - start), tol_m=tol_m)
        return self.hand_position()

    def reachable(self, target: np.ndarray, *, tol_m: float = 0.005) -> bool:
        """Whether the palm point can be put at ``target``."""
        try:
            self.ik(target, tol_m=tol_m)
            return True
        except UnreachableTarget:
            return False

    def reset_pose(self) -> None:
        """Arm down at the side (all joints zero), releasing anything held."""
        self.release()
        self._reset(np.zeros(self.n_joints))
        self.hold()

    def hold(self) -> None:
        """Position motors with a large force keep every joint where it is (against gravity and pushes)."""
        p.setJointMotorControlArray(self.body, list(range(self.n_joints)), p.POSITION_CONTROL,
                                    targetPositions=self.q.tolist(), forces=[500.0] * self.n_joints,
                                    physicsClientId=self.client)

    def _reset(self, q: np.ndarray) -> None:
        p.resetJointStatesMultiDof(self.body, self.arm, [[float(q[j])] for j in self.arm],
                                   targetVelocities=self._zero_velocities, physicsClientId=self.client)
        self.q = np.array(q, dtype=float)

    # --- grasping ----------------------------------------------------------------------

    def distance_to(self, body: int, *, max_m: float = 0.5) -> float:
        """Closest distance (m) between the glove and ``body`` (``max_m`` if farther; <= 0 touching)."""
        pts = p.getClosestPoints(self.body, body, max_m, linkIndexA=self.hand_link, physicsClientId=self.client)
        return min((c[8] for c in pts), default=float(max_m))

    def touching(self, body: int) -> bool:
        """Whether the glove touches ``body`` (within :data:`TOUCH_M`)."""
        return self.distance_to(body, max_m=0.05) <= TOUCH_M

    def grasp(self, body: int) -> bool:
        """Close the hand on ``body`` if the glove touches it; returns whether it is now held."""
        if self.holding is not None:
            return self.holding == body
        pts = p.getClosestPoints(self.body, body, 0.05, linkIndexA=self.hand_link, physicsClientId=self.client)
        if not pts or min(c[8] for c in pts) > TOUCH_M:
            return False
        closest = min(pts, key=lambda c: c[8])
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        # the fingers close: pull the object GRIP_SQUEEZE_M into the glove along the contact normal
        squeeze = np.array(closest[7]) * (closest[8] + GRIP_SQUEEZE_M)
        self._grip_offset = np.array(pos) + squeeze - self.hand_position()
        self._grip_orn = orn
        self._constraint = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                              (np.array(pos) + squeeze).tolist(), childFrameOrientation=orn,
                                              physicsClientId=self.client)
        p.changeConstraint(self._constraint, maxForce=60.0, physicsClientId=self.client)
        self.holding = body
        return True

    def attach(self, body: int) -> None:
        """Put ``body`` on the glove (just touching it, above the palm) and grasp it: the human starts holding it.

        The object keeps its orientation; its height above the palm is found by bisection on the
        glove–object distance.
        """
        lo, hi = 0.0, 0.25
        palm = self.hand_position()
        _, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        for _ in range(20):
            mid = 0.5 * (lo + hi)
            p.resetBasePositionAndOrientation(body, (palm + [0, 0, mid]).tolist(), orn, physicsClientId=self.client)
            lo, hi = (mid, hi) if self.distance_to(body) < 0.5 * TOUCH_M else (lo, mid)
        p.resetBasePositionAndOrientation(body, (palm + [0, 0, hi]).tolist(), orn, physicsClientId=self.client)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        if not self.grasp(body):
            raise SimulationError("attach: the object could not be put on the glove")

    def hold_upright(self) -> None:
        """Turn the held object upright in the hand, keeping its heading (a person sets an object down
        standing, not as it happened to be grasped); the constraint turns it over the next steps."""
        if self._constraint is None:
            return
        yaw = p.getEulerFromQuaternion(self._grip_orn)[2]
        self._grip_orn = p.getQuaternionFromEuler([0.0, 0.0, yaw])
        self._drag()

    def release(self) -> None:
        """Open the hand: remove the grasp constraint (no-op if nothing is held)."""
        if self._constraint is not None:
            p.removeConstraint(self._constraint, physicsClientId=self.client)
        self._constraint, self.holding = None, None

    @property
    def holding(self) -> int | None:
        """Body id of the object in the hand, or None (simulator state: for judges and the partner)."""
        return self._holding

    @holding.setter
    def holding(self, body: int | None) -> None:
        self._holding = body

    @property
    def constraint(self) -> int | None:
        """The grasp constraint's id while holding."""
        return self._constraint

    def _drag(self) -> None:
        if self._constraint is not None:
            p.changeConstraint(self._constraint, jointChildPivot=(self.hand_position() + self._grip_offset).tolist(),
                               jointChildFrameOrientation=self._grip_orn, maxForce=60.0, physicsClientId=self.client)

    # --- safety ------------------------------------------------------------------------

    def min_distance(self, other: int, *, max_m: float = 1.0, links: Iterable[int] | None = None) -> float:
        """Smallest distance (m) between ``other`` (e.g. the robot) and the human's body.

        PyBullet's closest points between the two bodies' collision shapes; objects are separate
        bodies, so contact *through* a handed-over object does not count. Negative = penetration.
        ``max_m`` is returned if nothing is closer.
        """
        pts = p.getClosestPoints(other, self.body, max_m, physicsClientId=self.client)
        if links is not None:
            keep = set(links)
            pts = [c for c in pts if c[3] in keep]
        return min((c[8] for c in pts), default=float(max_m))

    def contacts_with(self, other: int) -> int:
        """Number of contact points between ``other`` and the human's body after the last step."""
        return len(p.getContactPoints(other, self.body, physicsClientId=self.client))

    def remove(self) -> None:
        """Delete the body (and any grasp constraint)."""
        self.release()
        p.removeBody(self.body, physicsClientId=self.client)
