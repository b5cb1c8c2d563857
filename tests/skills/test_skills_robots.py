"""The skills on the Franka Panda: taught on its own scene (its spec's ready pose, wrist yaw, finger
signs, reach, shoulder and camera), one case per skill judged from the simulator's state as in
``test_skills_physics.py``, and a library that runs only on the robot it was taught on.

Handovers with the articulated partner do not work on the Panda yet (its give is dropped, its
take misses the object on the partner's palm), so pick and place are its cases here.

This module runs after ``test_skills_physics.py``, so the Panda's scene (kept for the session)
is built after Baxter's physics tests.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.sim.collab_scene import OBJECT_HEIGHT_M, Layout
from kinesym.sim.world import TABLE_TOP_Z
from kinesym.skills.teaching import put_in_gripper


@pytest.fixture
def robot() -> str:
    return "panda"


def test_pick_lifts_the_named_object_on_the_panda(scene, library):
    scene.reset(Layout.random(14, n_far=0))
    color = scene.layout.objects[14 % 3].color
    rest = {c: scene.object_position(c) for c in scene.colors}
    out = library.run("pick", scene, color=color)
    assert out.success, out.reason
    assert all(scene.finger_contacts(color)) and scene.object_position(color)[2] > rest[color][2] + 0.05
    for other in scene.colors:
        if other != color:
            assert np.linalg.norm(scene.object_position(other) - rest[other]) < 0.02


def test_place_on_the_panda(scene, library):
    scene.reset(Layout.random(22, n_far=0))
    color = scene.layout.objects[0].color
    put_in_gripper(scene, color)
    out = library.run("place", scene, region="right_tray")
    assert out.success, out.reason
    pos = scene.object_position(color)
    assert scene.region("right_tray").contains(pos) and pos[2] < TABLE_TOP_Z + OBJECT_HEIGHT_M


def test_far_object_is_out_of_the_panda_reach(scene, library):
    scene.reset(Layout.random(5, n_far=1))
    far = scene.layout.objects[0]
    assert far.x > scene.world.spec.reach_x[1]
    out = library.run("pick", scene, color=far.color)
    assert not out.success and out.reason == "target out of reach"


@pytest.mark.parametrize("robot", ["baxter", "panda"])
def test_the_coupled_fingers_open_as_the_spec_says(scene, robot):
    """The gear between the two fingers follows the spec's signs: both open together, symmetric."""
    scene.reset(Layout.random(7, n_far=0))
    spec = scene.world.spec
    for opening in (0.01, 0.02):
        scene.command_gripper(opening)
        scene.step(120)
        fq = scene.world.robot.finger_positions()
        assert np.allclose(fq, spec.finger_targets(opening), atol=1e-3)
        assert spec.opening_m(fq) == pytest.approx(spec.tip_gap_closed_m + 2 * opening, abs=2e-3)


def test_skills_run_only_on_the_robot_they_were_taught_on(taught):
    baxter_scene, baxter_skills = taught("baxter")
    panda_scene, panda_skills = taught("panda")
    assert baxter_skills.robot == "baxter" and panda_skills.robot == "panda"
    panda_scene.reset(Layout.random(6, n_far=0))
    with pytest.raises(InvalidParameterError, match="taught on the 'baxter' robot"):
        baxter_skills.run("pick", panda_scene, color=panda_scene.layout.objects[0].color)
    with pytest.raises(InvalidParameterError, match="taught on the 'panda' robot"):
        panda_skills.teach(baxter_scene, skills=["pick"])
