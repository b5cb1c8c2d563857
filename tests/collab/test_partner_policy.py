"""The partner's own policy: helpful works on its side and answers, busy answers late or not, erratic errs."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.collab.partner import BUSY_DELAY_S, BUSY_IGNORE_P, ERRATIC_P, PartnerPolicy
from kinesym.collab.tasks import SORT_TARGETS
from kinesym.errors import InvalidParameterError
from kinesym.sim.collab_scene import CollabScene, Layout, ObjectLayout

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
