"""The partner's own primitives: it picks only on touch, places where it means, and is judged for contacts."""

import numpy as np
import pybullet as p
import pytest

from kinesym.sim.collab_partner import ContactRecord
from kinesym.sim.hand_motion import SPEED_RANGE
from kinesym.sim.human import Human
from kinesym.sim.partner_motion import PartnerArm, nominal_duration
from kinesym.sim.world import TABLE_TOP_Z, ObjectSpec, Placement, World

CYL = ObjectSpec("cylinder", (0.02, 0.10), "green", 0.1)


@pytest.fixture(scope="module")
def setup():
    w = World("baxter", dt=1.0 / 120.0)
    h = Human(w)
    yield w, h
    w.close()


def _run(world, arm, primitive, target, body, limit_s=8.0):
    arm.start(primitive, target, body)
    t0 = world.time_s
    while arm.busy and world.time_s - t0 < limit_s:
        arm.update(world.time_s)
        world.step()
    return arm.actions[-1]


def test_partner_picks_on_touch_and_places_on_its_side(setup):
    world, human = setup
    world.clear()
    human.reset_pose()
    body = world.add_object(CYL, Placement(0.965, -0.20))
    world.settle(0.1)
    arm = PartnerArm(human, world.dt, np.random.default_rng(1))
    _run(world, arm, "rest", "", arm.go_rest())
    reach = _run(world, arm, "reach", "green", arm.reach(body))
    assert reach.success and human.holding == body and reach.t_end > reach.t_start
    assert human.distance_to(body) <= 0.005  # held only because the glove touches it
    place = _run(world, arm, "place", "partner_tray", arm.place(np.array([0.93, -0.45]), TABLE_TOP_Z, 0.05))
    world.settle(0.4)
    pos = np.array(p.getBasePositionAndOrientation(body, physicsClientId=world.client)[0])
    assert place.success and human.holding is None
    assert np.linalg.norm(pos[:2] - [0.93, -0.45]) < 0.03 and abs(pos[2] - (TABLE_TOP_Z + 0.05)) < 0.01


def test_partner_does_not_grasp_what_it_does_not_touch(setup):
    world, human = setup
    world.clear()
    human.reset_pose()
    body = world.add_object(CYL, Placement(0.60, -0.60))  # far out of the person's reach
    world.settle(0.1)
    arm = PartnerArm(human, world.dt, np.random.default_rng(2))
    reach = _run(world, arm, "reach", "green", arm.reach(body))
    assert not reach.success and human.holding is None


def test_moves_are_min_jerk_and_speeds_vary():
    speeds = []
    with World("baxter", dt=1.0 / 120.0) as world:
        human = Human(world)
        arm = PartnerArm(human, world.dt, np.random.default_rng(3))
        for _ in range(6):
            m = arm._motion(human.hand_position() + np.array([-0.2, 0.0, 0.1]))
            speeds.append(m.speed_factor)
            assert m.duration_s == pytest.approx(nominal_duration(m.length_m * 0 + np.linalg.norm(m.target - m.start))
                                                 / m.speed_factor)
            # bell-shaped: the hand is still at onset and arrival, fastest in between
            v = np.linalg.norm(m.velocity(np.array([m.onset_s, m.onset_s + m.duration_s / 2, m.arrival_s])), axis=1)
            assert v[0] < 0.05 * v[1] and v[2] < 0.05 * v[1]
    assert all(SPEED_RANGE[0] <= s <= SPEED_RANGE[1] for s in speeds) and np.ptp(speeds) > 0.2


def test_contacts_inside_an_exchange_do_not_count():
    rec = ContactRecord(contact_steps=[(1.0, 3), (2.0, 2), (5.0, 1)], shared_s=[2.2])
    assert rec.outside_exchange() == 4  # the contact at 2.0 s is 0.2 s from a shared touch
    assert ContactRecord(contact_steps=[(1.0, 1)]).outside_exchange() == 1
