"""The tabletop's state estimator: the state vector from the robot's own sensors.

Nothing here reads the simulator's object poses. The state is built from

* one chest-camera RGB-D frame: each object's 3-D centroid (colour segmentation and the
  depth at the mask's pixel centroid, :func:`kinesym.perception.locate`, moved to the world
  frame with the camera pose), or a *not visible* flag with the sentinel position
  :data:`SENTINEL`; the human's hand from its glove colour the same way;
* the gripper's finger joints (opening) and the fingers' touch (contact) sensing (held).

Layout of the vector (``state_names``), for colours ``c1, c2, ...`` in order::

    c_x, c_y, c_z, c_visible          (4 per object; world frame, metres; visible 0/1)
    gripper_opening, gripper_held     (tip gap in metres; 0/1)
    hand_x, hand_y, hand_z, hand_holding   (glove centroid, metres; 0/1)

``hand_holding`` is perceived too: some visible object's centroid lies within
:data:`HOLD_RADIUS_M` of the glove's.

Measurement hysteresis (our choice, a standard sensor dead band): a new centroid replaces
the previous estimate only if it moved more than :data:`DEADBAND_M`; likewise the opening
(:data:`OPENING_DEADBAND_M`). Objects the robot did not touch jitter by a millimetre from
frame to frame (depth quantization, a neighbour's occlusion, settling); without the dead
band every option would seem to change every variable, and the symbol learner, which finds
an option's effect from the variables it changes, would see none. 3.5 cm: a neighbour
placed in front of an object hides part of it and shifts its pixel centroid by 1.5-3.5 cm (measured).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinesym.errors import FrameError, ObjectNotFound
from kinesym.robots import RobotSpec
from kinesym.sim.human import GLOVE_COLOR
from kinesym.types import RGBDFrame

#: Position reported for an object (or the hand) the camera does not see (world frame, m).
SENTINEL = (0.0, 0.0, -1.0)
#: A centroid must move farther than this to replace the previous estimate (m).
DEADBAND_M = 0.035
#: Gripper-opening dead band (m).
OPENING_DEADBAND_M = 0.004
#: An object this close to the glove's centroid is held by the human (m): it stands on the palm, ~10 cm above the glove.
HOLD_RADIUS_M = 0.16
#: Smallest blob (pixels) that counts as a sighting at 320 x 240.
MIN_AREA_PX = 12
GLOVE = GLOVE_COLOR


def state_names(colors: Sequence[str]) -> tuple[str, ...]:
    """The state-variable names for objects of ``colors`` (module docstring)."""
    names: list[str] = []
    for c in colors:
        names += [f"{c}_x", f"{c}_y", f"{c}_z", f"{c}_visible"]
    names += ["gripper_opening", "gripper_held", "hand_x", "hand_y", "hand_z", "hand_holding"]
    return tuple(names)


class StateLayout:
    """Index arithmetic over the state vector of :func:`state_names`.

    Parameters
    ----------
    colors : sequence of str
    """

    def __init__(self, colors: Sequence[str]) -> None:
        self.colors = tuple(colors)
        self.names = state_names(self.colors)
        n = 4 * len(self.colors)
        self.opening, self.held = n, n + 1
        self.hand = slice(n + 2, n + 5)
        self.holding = n + 5

    def position(self, s: np.ndarray, color: str) -> np.ndarray:
        """Perceived centroid (3,) of ``color`` in state ``s`` (the sentinel if not visible)."""
        i = 4 * self.colors.index(color)
        return np.asarray(s[i:i + 3], float)

    def visible(self, s: np.ndarray, color: str) -> bool:
        """Whether ``color`` was seen."""
        return bool(s[4 * self.colors.index(color) + 3] > 0.5)

    def gripper_held(self, s: np.ndarray) -> bool:
        return bool(s[self.held] > 0.5)

    def hand_position(self, s: np.ndarray) -> np.ndarray:
        return np.asarray(s[self.hand], float)

    def hand_holding(self, s: np.ndarray) -> bool:
        return bool(s[self.holding] > 0.5)

    def near_hand(self, s: np.ndarray, color: str) -> bool:
        """Whether ``color`` is visible within :data:`HOLD_RADIUS_M` of the visible glove."""
        hand = self.hand_position(s)
        if not self.visible(s, color) or hand[2] == SENTINEL[2]:
            return False
        return bool(np.linalg.norm(self.position(s, color) - hand) <= HOLD_RADIUS_M)


def perceive_centroid(frame: RGBDFrame, color: str) -> np.ndarray | None:
    """World-frame centroid (3,) of the ``color`` blob in ``frame``, or None if not seen."""
    from kinesym.perception import locate
    from kinesym.perception.camera import camera_to_world

    try:
        obs = locate(frame, color, plan=False, min_area_px=MIN_AREA_PX)
    except (ObjectNotFound, FrameError):
        return None
    c = np.asarray(obs.centroid, float)
    if not np.all(np.isfinite(c)):
        return None
    return camera_to_world(frame.T_world_camera, c)


class StateEstimator:
    """Builds the state vector from a frame and the gripper's sensors, with hysteresis.

    Parameters
    ----------
    colors : sequence of str
        Object colours, in state order.
    robot : RobotSpec
        The robot whose finger joints give the gripper opening (the collaborative scene's).
    """

    def __init__(self, colors: Sequence[str], robot: RobotSpec) -> None:
        self.layout = StateLayout(colors)
        self.robot = robot
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the previous estimate (a new episode)."""
        self._last = None

    def estimate(self, frame: RGBDFrame, finger_q: np.ndarray, touch: tuple[bool, bool]) -> np.ndarray:
        """The state vector for one frame and the gripper's readings.

        Parameters
        ----------
        frame : RGBDFrame
            Chest-camera frame (world pose in ``T_world_camera``).
        finger_q : array, shape (2,)
            Finger joint positions ``[left, right]`` (m; the right one is negative when open).
        touch : (bool, bool)
            Whether each finger touches something.

        Returns
        -------
        ndarray, shape (len(state_names),)
        """
        L = self.layout
        s = np.zeros(len(L.names))
        prev = self._last
        for k, color in enumerate(L.colors):
            c = perceive_centroid(frame, color)
            i = 4 * k
            if c is None:
                s[i:i + 3], s[i + 3] = SENTINEL, 0.0
                continue
            if prev is not None and prev[i + 3] > 0.5 and np.linalg.norm(c - prev[i:i + 3]) <= DEADBAND_M:
                c = prev[i:i + 3]
            s[i:i + 3], s[i + 3] = c, 1.0
        opening = round(self.robot.opening_m(finger_q), 3)
        if prev is not None and abs(opening - prev[L.opening]) <= OPENING_DEADBAND_M:
            opening = float(prev[L.opening])
        s[L.opening] = opening
        s[L.held] = float(all(touch) and opening > self.robot.tip_gap_closed_m + 0.004)
        hand = perceive_centroid(frame, GLOVE)
        if hand is None:
            s[L.hand] = SENTINEL
        else:
            if prev is not None and prev[L.hand][2] != SENTINEL[2] and np.linalg.norm(hand - prev[L.hand]) <= DEADBAND_M:
                hand = prev[L.hand]
            s[L.hand] = hand
        s[L.holding] = float(any(L.near_hand(s, c) for c in L.colors))
        self._last = s.copy()
        return s
