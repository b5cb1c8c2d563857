"""The partner's own policy: helpful works on its side and answers, busy answers late or not, erratic errs."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from kinesym.collab.partner import BUSY_DELAY_S, BUSY_IGNORE_P, ERRATIC_P, FREE_M, PartnerPolicy
from kinesym.collab.tasks import SORT_TARGETS
from kinesym.errors import InvalidParameterError
from kinesym.sim.collab_layout import OBJECT_HEIGHT_M
from kinesym.sim.collab_scene import CollabScene, Layout, ObjectLayout
from kinesym.sim.world import TABLE_TOP_Z

LAYOUT = Layout((ObjectLayout("green", "box", 0.965, -0.14), ObjectLayout("blue", "cylinder", 0.62, -0.30),
                 ObjectLayout("yellow", "prism", 0.965, -0.25)), seed=5)


@pytest.fixture(scope="module")
def scene():
    s = CollabScene(LAYOUT, robot="baxter", width=160, height=120)
    yield s
    s.close()


def test_helpful_partner_sorts_its_side_and_passes_what_is_asked(scene):
    scene.partner.policy = PartnerPolicy("helpful", dict(SORT_TARGETS))
    scene.reset(LAYOUT)
    scene.step(int(6.0 / scene.world.dt))
    with scene.judging():
        assert scene.region_of("yellow") == "partner_tray"  # its own side of the goal, unasked
        assert scene.object_position("green")[0] > 0.9  # green is the robot's: not touched unasked
    scene.signal("request", "green")
    scene.step(int(7.0 / scene.world.dt))
    with scene.judging():
        green = scene.object_position("green")
    assert green[0] < 0.80 and abs(green[2] - (-0.15)) < 0.01  # standing in the robot's reach
    req = scene.partner.policy.requests
    assert [(r.color, r.answer) for r in req] == [("green", "passed")]
    prims = [(a.primitive, a.target) for a in scene.partner.actions]
    assert ("reach", "yellow") in prims and ("place", "partner_tray") in prims and ("reach", "green") in prims
    assert scene.partner.record.outside_exchange() == 0


#: blue stands in the middle of the pass zone, so a passed object must go beside it
CROWDED = Layout((ObjectLayout("green", "box", 0.965, -0.246), ObjectLayout("blue", "cylinder", 0.664, -0.227),
                  ObjectLayout("yellow", "prism", 0.609, -0.348)), seed=34)


def test_a_passed_object_stands_upright_clear_of_its_neighbours(scene):
    scene.partner.policy = PartnerPolicy("helpful", dict(SORT_TARGETS))
    scene.reset(CROWDED)
    scene.signal("request", "green")
    scene.step(int(8.0 / scene.world.dt))
    with scene.judging():
        c = scene.world.client
        green, blue = (np.array(pb.getBasePositionAndOrientation(scene.body(k), physicsClientId=c)[0]) for k in ("green", "blue"))
        roll, pitch, _ = pb.getEulerFromQuaternion(pb.getBasePositionAndOrientation(scene.body("green"), physicsClientId=c)[1])
    assert scene.in_reach(green[:2])
    assert abs(roll) < 0.2 and abs(pitch) < 0.2 and abs(green[2] - (-0.15)) < 0.01  # set down standing, not dropped
    assert np.linalg.norm(green[:2] - blue[:2]) > 0.07  # not on top of blue (the spot aims for FREE_M)
    assert [r.answer for r in scene.partner.policy.requests] == ["passed"]


def test_the_partner_lets_go_only_once_the_object_stands_on_the_table(scene):
    scene.partner.policy = None  # the arm alone: reach for green, set it down in the robot's reach
    scene.reset(CROWDED)
    arm, human, body = scene.partner.arm, scene.partner.human, scene.body("green")
    arm.start("reach", "green", arm.reach(body))
    while arm.busy:
        scene.step(1)
    assert human.holding == body
    arm.start("place", "robot", arm.place(np.array([0.66, -0.33]), TABLE_TOP_Z, OBJECT_HEIGHT_M / 2))
    released_z = None
    while arm.busy:
        scene.step(1)
        if released_z is None and human.holding is None:
            with scene.judging():
                released_z = scene.object_position("green")[2]
    stand_z = TABLE_TOP_Z + OBJECT_HEIGHT_M / 2
    assert released_z is not None and abs(released_z - stand_z) < 0.012  # not dropped from the palm's edge
    with scene.judging():
        assert abs(scene.object_position("green")[2] - stand_z) < 0.005


def test_with_no_free_spot_the_partner_takes_the_clearest_one(scene):
    scene.reset(CROWDED)
    policy = PartnerPolicy("helpful", dict(SORT_TARGETS), seed=2)
    with scene.judging():
        others = [scene.object_position(k)[:2] for k in ("blue", "yellow")]
        # a zone too small to keep FREE_M from blue: the spot is the candidate farthest from it, not the middle
        x_range, y_range = (0.63, 0.69), (-0.26, -0.20)
        spot = policy._free_spot(scene, x_range, y_range, scene.body("green"))
    gap = min(np.linalg.norm(spot - o) for o in others)
    middle = np.array([np.mean(x_range), np.mean(y_range)])
    assert gap < FREE_M and gap > min(np.linalg.norm(middle - o) for o in others) + 0.01


def test_busy_answers_late_or_never_at_the_stated_rates():
    policy = PartnerPolicy("busy", dict(SORT_TARGETS), seed=3)
    delays = [policy._answer_delay() for _ in range(2000)]
    ignored = np.mean([d is None for d in delays])
    assert abs(ignored - BUSY_IGNORE_P) < 0.03
    late = np.array([d for d in delays if d is not None])
    assert late.min() >= BUSY_DELAY_S[0] and late.max() <= BUSY_DELAY_S[1]
    assert PartnerPolicy("helpful", dict(SORT_TARGETS))._answer_delay() == 0.0


def test_erratic_errs_in_about_one_placement_in_five(scene):
    scene.reset(LAYOUT)
    policy = PartnerPolicy("erratic", dict(SORT_TARGETS), seed=1)
    kinds = []
    with scene.judging():
        for _ in range(400):
            policy._take_back = None
            dest = policy._destination(scene, "yellow", scene.body("yellow"))
            kinds.append("wrong" if dest[0] != "tray" else "take_back" if policy._take_back else "right")
    errors = np.mean([k != "right" for k in kinds])
    assert abs(errors - ERRATIC_P) < 0.05 and {"wrong", "take_back"} <= set(kinds)
    helpful = PartnerPolicy("helpful", dict(SORT_TARGETS))
    with scene.judging():
        assert all(helpful._destination(scene, "yellow", scene.body("yellow"))[0] == "tray" for _ in range(50))


def test_unknown_profile_is_refused():
    with pytest.raises(InvalidParameterError):
        PartnerPolicy("lazy", dict(SORT_TARGETS))
