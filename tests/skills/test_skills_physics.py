"""Each skill, executed by its ProMP in physics, does what its name says (judged here from the
simulator's own state, independently of the skill's judge). The same on the Franka Panda:
``test_skills_robots.py``."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.sim.collab_scene import OBJECT_HEIGHT_M, Layout
from kinesym.sim.world import TABLE_TOP_Z
from kinesym.skills.teaching import put_in_gripper

SEEDS = (11, 12, 13)


def _near(scene, k: int) -> str:
    return scene.layout.objects[k].color


def _lifted_in_gripper(scene, color: str, rest_z: float) -> bool:
    return bool(all(scene.finger_contacts(color)) and scene.object_position(color)[2] > rest_z + 0.05)


@pytest.mark.parametrize("seed", SEEDS)
def test_pick_lifts_the_named_object(scene, library, seed):
    scene.reset(Layout.random(seed, n_far=0))
    color = _near(scene, seed % 3)
    rest = {c: scene.object_position(c) for c in scene.colors}
    out = library.run("pick", scene, color=color)
    assert out.success, out.reason
    assert _lifted_in_gripper(scene, color, rest[color][2])
    assert 2.0 <= out.duration_s <= 6.5
    for other in scene.colors:  # only the named object moved
        if other != color:
            assert np.linalg.norm(scene.object_position(other) - rest[other]) < 0.02
    assert scene.carry is not None and scene.carry.color == color
    assert out.color == color and len(out.context) == len(library["pick"].context_names)
    assert out.cpu_s is not None and out.cpu_s > 0.0 and out.wall_s > 0.0


def _handed_over(scene, seed: int, k: int) -> str:
    """Layout ``seed`` with its object ``k`` put into the robot's gripper by the teacher."""
    scene.reset(Layout.random(seed, n_far=0))
    color = _near(scene, k)
    put_in_gripper(scene, color)
    return color


@pytest.mark.parametrize(("seed", "region"), [(21, "left_tray"), (22, "right_tray")])
def test_place_puts_the_held_object_in_the_region(scene, library, seed, region):
    color = _handed_over(scene, seed, 0)
    out = library.run("place", scene, region=region)
    assert out.success, out.reason
    pos = scene.object_position(color)
    assert scene.region(region).contains(pos)
    assert pos[2] < TABLE_TOP_Z + OBJECT_HEIGHT_M  # resting on the table, not in the air
    assert not any(scene.finger_contacts(color))
    assert scene.carry is None
    assert (out.color, out.region) == (color, region)


@pytest.mark.parametrize("seed", (31, 32))
def test_give_leaves_the_object_in_the_partners_hand(scene, library, seed):
    color = _handed_over(scene, seed, 1)
    t0 = scene.partner.clock
    out = library.run("give", scene)
    assert out.success, out.reason
    takes = [a for a in scene.partner.actions if a.primitive == "take" and a.t_start >= t0]
    assert takes and takes[0].target == color and takes[0].success  # the partner's hand took it
    assert not any(scene.finger_contacts(color)) and scene.carry is None


@pytest.mark.parametrize("seed", (41, 42))
def test_take_gets_the_object_from_the_partner(scene, library, seed):
    scene.reset(Layout.random(seed, n_far=0))
    color = _near(scene, 2)
    scene.hold_out(color, scene.layout.hand)
    scene.step(24)
    out = library.run("take", scene)
    assert out.success, out.reason
    assert scene.partner.human.holding is None
    assert all(scene.finger_contacts(color))
    assert scene.object_position(color)[2] > TABLE_TOP_Z + OBJECT_HEIGHT_M
    assert scene.carry is not None and scene.carry.color == color


def test_pick_then_place_next_to_an_object_already_in_the_tray(scene, library):
    """A chain as a task runs it: the robot's own pick, then place beside a perceived object."""
    scene.reset(Layout.random(23, n_far=0))
    first, second = _near(scene, 0), _near(scene, 1)
    for color in (first, second):
        assert library.run("pick", scene, color=color).success
        out = library.run("place", scene, region="left_tray")
        assert out.success, out.reason
    a, b = scene.object_position(first), scene.object_position(second)
    assert scene.region_of(first) == scene.region_of(second) == "left_tray"
    assert np.linalg.norm(a[:2] - b[:2]) > 0.04  # not stacked or knocked over each other


def test_far_object_is_out_of_reach_and_the_arm_stays(scene, library):
    scene.reset(Layout.random(5, n_far=1))
    far = scene.layout.objects[0]
    assert far.x > 0.9
    q0 = scene.world.robot.joint_positions()
    out = library.run("pick", scene, color=far.color)
    assert not out.success and out.reason == "target out of reach"
    assert out.duration_s == 0.0
    assert np.allclose(scene.world.robot.joint_positions(), q0, atol=1e-3)


def test_place_and_give_need_a_held_object(scene, library):
    scene.reset(Layout.random(6, n_far=0))
    assert library.run("place", scene, region="left_tray").reason == "nothing held"
    assert library.run("give", scene).reason == "nothing held"
    assert library.run("take", scene).reason == "the hand holds nothing"


def test_an_episode_does_not_remember_the_steps_before_its_reset(scene, library):
    """A reused world gives the same physics as a fresh one: reset restarts the partner's clock,
    so a take (the hand lets go on the robot's squeeze) ends the same whatever number of steps ran
    before. This is what makes parallel collection give the
    same data whatever the number of workers."""

    def take_after(offset_steps: int) -> tuple:
        scene.step(offset_steps)  # the end of some earlier episode
        scene.reset(Layout.random(43, n_far=0))
        color = _near(scene, 1)
        scene.hold_out(color, scene.layout.hand)
        scene.step(24)
        out = library.run("take", scene)
        steps = round(out.duration_s / scene.world.dt)  # whole steps: the float clock's sum is not physics
        return out.success, steps, tuple(scene.object_position(color)), tuple(scene.world.robot.joint_positions())

    first = take_after(0)
    for later in (take_after(1), take_after(3)):
        assert later[:2] == first[:2]  # the same outcome after the same number of steps
        # the same poses up to the solver's warm-start residue of the shared world (~1e-7 m)
        np.testing.assert_allclose(np.r_[later[2], later[3]], np.r_[first[2], first[3]], atol=1e-5)
