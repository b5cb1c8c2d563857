"""One Baxter world per test module (loading the URDF costs ~1.5 s)."""

from __future__ import annotations

import pytest

from kinesym.sim.world import World


@pytest.fixture(scope="module")
def world():
    w = World("baxter")
    yield w
    w.close()


@pytest.fixture
def clean_world(world):
    """The module's world with no objects and the arm at the ready pose."""
    world.clear()
    world.reset_robot()
    return world
