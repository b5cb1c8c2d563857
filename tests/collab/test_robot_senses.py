"""The robot senses like a robot: its side runs with the partner's and the objects' ground truth made to raise.

Every accessor of simulator ground truth about the partner or the objects — the scene's object
poses, regions and holds, the human's hand pose, grasp and distances, and PyBullet's base poses,
velocities and link states of any body but the robot — raises :class:`GroundTruthRead` unless a
judge (or the partner, a person who sees the table) reads it inside ``scene.judging()``. The
state estimator, the options (skills, the request, the safety monitor) then run episodes of
the collaborative task; only the judges may look.
"""

from __future__ import annotations

import sys

import numpy as np
import pybullet as p
import pytest

from kinesym.collab.cache import cached_skills
from kinesym.collab.tabletop import Tabletop
from kinesym.sim.collab_scene import CollabScene
from kinesym.sim.human import Human


class GroundTruthRead(AssertionError):
    """Robot-side code read the simulator's ground truth."""


#: Modules allowed to read poses outside a judge: the simulator making the camera's image — the
#: render cache (is the image the same?, in the world's own set-up) and the backdrop camera (has a
#: still link moved, so that its backdrop must be drawn again?). Both give the image a full render
#: gives, pixel for pixel (tests/sim/test_collab_camera.py); what the robot decides on is that image.
ALLOWED_CALLERS = ("kinesym.sim.world", "kinesym.sim.backdrop")


@pytest.fixture(scope="module")
def domain():
    d = Tabletop("sort", skills_dir=str(cached_skills()), partner="helpful")
    yield d
    d.close()


def _guard(monkeypatch, scene: CollabScene) -> list[str]:
    reads: list[str] = []
    robot = scene.world.robot.body

    def check(name: str, body: int | None = None) -> None:
        if scene.judge_depth > 0 or (body is not None and body == robot):
            return
        caller = sys._getframe(2).f_globals.get("__name__", "")
        if caller.startswith(ALLOWED_CALLERS):
            return
        reads.append(f"{name} from {caller}")
        raise GroundTruthRead(f"robot-side code read {name} (from {caller})")

    for name in ("getBasePositionAndOrientation", "getBaseVelocity", "getLinkState", "getLinkStates"):
        real = getattr(p, name)

        def wrapped(body, *args, _real=real, _name=name, **kwargs):
            check(f"pybullet.{_name}", body)
            return _real(body, *args, **kwargs)
        monkeypatch.setattr(p, name, wrapped)
    for cls, names in ((CollabScene, ("object_position", "region_of", "held_by_robot", "finger_contacts")),
                       (Human, ("hand_pose", "hand_position", "distance_to", "touching", "min_distance",
                                "contacts_with"))):
        for name in names:
            real = getattr(cls, name)

            def method(self, *args, _real=real, _name=f"{cls.__name__}.{name}", **kwargs):
                check(_name)
                return _real(self, *args, **kwargs)
            monkeypatch.setattr(cls, name, method)
    holding = Human.holding

    def get_holding(self, _prop=holding):
        check("Human.holding")
        return _prop.fget(self)
    monkeypatch.setattr(Human, "holding", property(get_holding, holding.fset))
    return reads


def test_robot_side_runs_with_ground_truth_raising(domain, monkeypatch):
    s = domain.reset(1_000_123)
    scene = domain.scene
    reads = _guard(monkeypatch, scene)
    ran = []
    for _ in range(4):
        avail = domain.available(s)
        if not avail.any():
            break
        k = int(np.flatnonzero(avail)[0])
        s, _, done, info = domain.step(k)
        ran.append((domain.options[k], info["success"]))
        if done:
            break
    assert ran and not reads, reads
    with scene.judging():  # the judge may look
        assert all(isinstance(scene.region_of(c), str | type(None)) for c in scene.colors)


def test_guard_catches_a_ground_truth_read(domain, monkeypatch):
    domain.reset(1_000_124)
    scene = domain.scene
    _guard(monkeypatch, scene)
    with pytest.raises(GroundTruthRead):
        scene.object_position(scene.colors[0])
    with pytest.raises(GroundTruthRead):
        _ = scene.partner.human.holding
