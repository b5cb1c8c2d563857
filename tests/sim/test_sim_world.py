"""Scene building, validation and determinism of the PyBullet world."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.sim.world import TABLE_TOP_Z, ObjectSpec, Placement, random_placements


@pytest.mark.parametrize("spec,orientation,height", [
    (ObjectSpec("cylinder", (0.02, 0.10)), "vertical", 0.05),
    (ObjectSpec("cylinder", (0.02, 0.10)), "horizontal", 0.02),
    (ObjectSpec("box", (0.04, 0.03, 0.10), color="blue"), "vertical", 0.05),
    (ObjectSpec("box", (0.04, 0.03, 0.10), color="blue"), "horizontal", 0.02),
])
def test_objects_rest_on_the_table_in_their_orientation(clean_world, spec, orientation, height):
    body = clean_world.add_object(spec, Placement(0.65, -0.3, 0.7, orientation))
    clean_world.settle(0.5)
    pos, R = clean_world.object_pose(body)
    assert pos[2] == pytest.approx(TABLE_TOP_Z + height, abs=2e-3)
    np.testing.assert_allclose(pos[:2], [0.65, -0.3], atol=2e-3)
    long_axis = R[:, 2]
    if orientation == "vertical":
        assert abs(long_axis[2]) > 0.999
    else:
        assert abs(long_axis[2]) < 1e-3
        assert abs(long_axis[:2] @ [np.cos(0.7), np.sin(0.7)]) > 0.999  # along the yaw


def test_the_same_calls_give_the_same_physics(clean_world):
    def run() -> tuple[np.ndarray, np.ndarray]:
        clean_world.clear()
        clean_world.reset_robot()
        body = clean_world.add_object(ObjectSpec(), Placement(0.6, -0.3, 0.2, "horizontal"))
        q1 = clean_world.ready_q + 0.2
        clean_world.robot.track(np.array([0.0, 0.5]), np.array([clean_world.ready_q, q1]), clean_world.step,
                                clean_world.dt)
        clean_world.settle(0.3)
        return clean_world.robot.joint_positions(), clean_world.object_pose(body)[0]

    a, b = run(), run()
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_bad_objects_and_placements_are_rejected():
    with pytest.raises(InvalidParameterError, match="shape"):
        ObjectSpec("sphere", (0.02,))
    with pytest.raises(InvalidParameterError, match="size"):
        ObjectSpec("box", (0.02, 0.1))
    with pytest.raises(InvalidParameterError, match="color"):
        ObjectSpec(color="red")  # Baxter is red
    with pytest.raises(InvalidParameterError, match="not on the table"):
        Placement(2.0, 0.0)
    with pytest.raises(InvalidParameterError, match="orientation"):
        Placement(0.6, -0.3, 0.0, "diagonal")


def test_random_placements_are_seeded_and_cover_the_region():
    a = random_placements(8, x_range=(0.55, 0.75), y_range=(-0.4, -0.2), seed=4)
    b = random_placements(8, x_range=(0.55, 0.75), y_range=(-0.4, -0.2), seed=4)
    assert a == b
    xs = np.array([p.x for p in a])
    # one placement per eighth of the x range (stratified)
    assert sorted(np.floor((xs - 0.55) / 0.025).astype(int)) == list(range(8))
    assert {p.orientation for p in a} == {"vertical", "horizontal"}


def test_reset_robot_leaves_nothing_of_earlier_episodes(clean_world):
    """Every robot joint (the idle arm and head too) is back at its creation state, at rest: an
    episode does not depend on the episodes the world ran before (collection workers rely on it)."""
    import pybullet as p

    w = clean_world
    body, c = w.robot.body, w.client
    joints = [j for j in range(p.getNumJoints(body, physicsClientId=c))
              if p.getJointInfo(body, j, physicsClientId=c)[2] != p.JOINT_FIXED]
    before = [p.getJointState(body, j, physicsClientId=c)[:2] for j in joints]
    idle = [j for j in joints if j not in set(w.robot.arm) | set(w.robot.fingers)]
    assert idle  # Baxter's other arm and head
    for j in idle:
        p.resetJointState(body, j, 0.1, 0.5, physicsClientId=c)  # what a long episode's drift would leave
    w.robot.command_arm(w.ready_q + 0.2)
    w.step(60)
    w.reset_robot()
    assert [p.getJointState(body, j, physicsClientId=c)[:2] for j in joints] == before
