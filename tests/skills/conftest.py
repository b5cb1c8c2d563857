"""One collaborative scene and one taught skill library per robot for the whole test session.

Teaching is the expensive part (about 30 demonstrations in physics), so each robot's library is
taught once, with a few demonstrations per skill, and every test resets the scene to its own
layout. Tests run on Baxter unless they parametrize ``robot`` (``"panda"`` for the Franka Panda).
"""

from __future__ import annotations

import pytest

from kinesym.collab.partner import PartnerPolicy
from kinesym.sim.collab_scene import OBJECT_COLORS, CollabScene, Layout
from kinesym.skills import SkillLibrary

#: Few demonstrations, still enough to span each skill's context region (see DEFAULT_DEMOS).
TEST_DEMOS = {"pick": 12, "place": 8, "give": 9, "take": 10}


@pytest.fixture(scope="session")
def taught():
    """``taught(robot) -> (scene, library)``, built and taught on first use."""
    made: dict[str, tuple[CollabScene, SkillLibrary]] = {}

    def get(robot: str) -> tuple[CollabScene, SkillLibrary]:
        if robot not in made:
            scene = CollabScene(Layout.random(0), robot=robot, width=320, height=240)
            # a helpful partner takes what is held out (the give demonstrations need one)
            scene.partner.policy = PartnerPolicy("helpful", {c: "left_tray" for c in OBJECT_COLORS})
            # the Panda does not yet take an object the articulated partner holds out (its fingers miss
            # the object on the palm: 2 of 30 demonstrations succeed), so its library has no take skill
            skills = [k for k in TEST_DEMOS if robot == "baxter" or k != "take"]
            made[robot] = (scene, SkillLibrary().teach(scene, skills=skills, n_demos=TEST_DEMOS, seed=0))
        return made[robot]

    yield get
    for scene, _ in made.values():
        scene.close()


@pytest.fixture
def robot() -> str:
    """The robot of a test; parametrize ``robot`` to run it on another."""
    return "baxter"


@pytest.fixture
def scene(taught, robot):
    return taught(robot)[0]


@pytest.fixture
def library(taught, robot):
    return taught(robot)[1]
