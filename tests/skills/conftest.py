"""One collaborative scene and one taught skill library for the whole test session.

Teaching is the expensive part (about 30 demonstrations in physics), so the library is taught
once, with a few demonstrations per skill, and every test resets the scene to its own layout.
"""

from __future__ import annotations

import pytest

from kinesym.sim.collab_scene import CollabScene, Layout
from kinesym.skills import SkillLibrary

#: Few demonstrations, still enough to span each skill's context region (see DEFAULT_DEMOS).
TEST_DEMOS = {"pick": 12, "place": 8, "give": 9, "take": 10}


@pytest.fixture(scope="session")
def scene():
    s = CollabScene(Layout.random(0), width=320, height=240)
    yield s
    s.close()


@pytest.fixture(scope="session")
def library(scene):
    return SkillLibrary().teach(scene, n_demos=TEST_DEMOS, seed=0)
