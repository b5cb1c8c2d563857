"""The one handover system: each kind's set-up, approach, meeting point and the judge of an exchange's end,
checked on the real handover scene (Baxter and the articulated person in PyBullet)."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.pipeline.handover_run import HandoverConfig, motions
from kinesym.sim.contacts import finger_contacts
from kinesym.sim.exchange import APPROACH_M, DIRECTIONS, GIVE, TAKE, handover_kind
from kinesym.sim.handover_sim import GRIP_BELOW_TOP_M, HANDOVER_OBJECT, HandoverScene
from kinesym.sim.min_jerk import min_jerk


@pytest.fixture(scope="module")
def scene():
    sc = HandoverScene.create("baxter", width=64, height=48)
    yield sc
    sc.close()


def _motion(direction: str):
    return motions(HandoverConfig(seed=3), direction, 1, unseen=True)[0]


def test_kinds_by_name_and_bad_names():
    assert DIRECTIONS == ("give", "take")
    assert handover_kind("give") is GIVE and handover_kind(TAKE) is TAKE
    assert GIVE.robot_gives and not TAKE.robot_gives
    with pytest.raises(InvalidParameterError, match="direction"):
        handover_kind("pass")


def test_the_giver_holds_the_object_at_the_start(scene):
    scene.reset("give", _motion("give"))
    assert scene.human.holding is None
    assert all(scene.world.robot.finger_positions() != 0)
    assert GIVE.end_failure(scene.robot, scene.human, scene.body) == "human does not hold the object at the end"
    scene.reset("take", _motion("take"))
    assert scene.human.holding == scene.body
    assert TAKE.end_failure(scene.robot, scene.human, scene.body) == "robot lost the object"


def _both_hold(scene):
    """The robot at the give meeting point with the object closed in its gripper, the person's hand on it."""
    m = _motion("give")
    scene.reset("give", m)
    robot, human, body = scene.robot, scene.human, scene.body
    robot.reset_arm(robot.ik(scene.robot_target(GIVE, m.target), scene.orientation, seed=scene.q_start))
    GIVE.hold_in_giver(robot, human, body, HANDOVER_OBJECT, GRIP_BELOW_TOP_M)
    human.set_hand(m.target, tol_m=0.01)
    scene.world.settle(0.2)
    assert human.grasp(body) and all(finger_contacts(robot, body))
    return robot, human, body


def test_give_ends_well_only_in_the_hand_and_out_of_the_fingers(scene):
    robot, human, body = _both_hold(scene)
    assert GIVE.end_failure(robot, human, body) == "robot did not let go"
    robot.command_gripper(robot.finger_limit_m)
    scene.world.settle(0.3)
    robot.reset_arm(scene.q_start)  # the arm away, the person keeps the object
    assert human.holding == body and not any(finger_contacts(robot, body))
    assert GIVE.end_failure(robot, human, body) == ""
    human.release()
    assert GIVE.end_failure(robot, human, body) == "human does not hold the object at the end"
    # a partner who took it and went on with it: their own log says so, the hand need not hold it now
    assert GIVE.end_failure(robot, human, body, received_earlier=True) == ""


def test_take_ends_well_only_in_both_fingers_and_out_of_the_hand(scene):
    robot, human, body = _both_hold(scene)
    assert TAKE.end_failure(robot, human, body) == "human did not let go"
    human.release()
    human.set_hand(human.hand_position() + np.array([0.12, 0.0, -0.05]), tol_m=0.02)
    scene.world.settle(0.2)
    assert all(finger_contacts(robot, body))
    assert TAKE.end_failure(robot, human, body) == ""
    z = float(scene.object_position()[2])
    assert TAKE.end_failure(robot, human, body, min_height_m=z + 0.05, moved_m=z + 0.10) == "dropped"  # held, but too low
    robot.command_gripper(robot.finger_limit_m)
    scene.world.settle(0.5)
    assert TAKE.end_failure(robot, human, body) in {"robot lost the object", "robot does not hold the object at the end"}


@pytest.mark.parametrize("kind", [GIVE, TAKE])
def test_the_meeting_point_touches_the_glove_along_the_kinds_axis(scene, kind):
    scene.reset(kind, _motion(kind.name))
    palm = scene.human.hand_position()
    goal = scene.robot_target(kind, palm)
    centre = goal - np.array([0.0, 0.0, HANDOVER_OBJECT.length / 2 - GRIP_BELOW_TOP_M])
    offset = centre - palm
    axis = np.asarray(kind.palm_to_object)
    assert np.linalg.norm(offset - axis * (offset @ axis)) < 1e-9  # along the axis only
    assert 0.005 < offset @ axis < 0.25


@pytest.mark.parametrize("kind", [GIVE, TAKE])
def test_approach_paths_run_from_start_to_goal(kind):
    start, goal = np.array([0.5, -0.4, 0.0]), np.array([0.75, -0.25, 0.0])
    path = kind.approach_path(start, goal, 40)
    assert path.shape == (40, 3)
    np.testing.assert_allclose(path[0], start, atol=1e-12)
    np.testing.assert_allclose(path[-1], goal, atol=1e-12)
    assert path[:, 2].max() > 0.01  # bowed upward between two points at one height
    if kind is TAKE:  # the last part comes straight down from APPROACH_M above the goal
        last = path[min_jerk(np.linspace(0.0, 1.0, 40)) >= 0.8]
        assert len(last) >= 3 and np.all(last[:, 2] <= goal[2] + APPROACH_M + 1e-12)
        np.testing.assert_allclose(last[:, :2], np.broadcast_to(goal[:2], last[:, :2].shape), atol=1e-3)

