"""The one hold judge: finger limits from the RobotSpec (its finger signs), then height, then contacts."""

from __future__ import annotations

import pytest

from kinesym.sim.contacts import LIMIT_TOL_M, fingers_within_limits, hold_failure
from kinesym.sim.robot_spec import get_robot_spec

BAXTER, PANDA = get_robot_spec("baxter"), get_robot_spec("panda")


def test_finger_limits_follow_the_spec_signs():
    half = 0.5 * BAXTER.finger_travel_m
    assert fingers_within_limits(BAXTER, (half, -half))  # Baxter's right finger closes with negative q
    assert not fingers_within_limits(BAXTER, (half, half))
    assert fingers_within_limits(PANDA, (0.01, 0.01))  # both of Panda's fingers open with positive q
    assert not fingers_within_limits(PANDA, (0.01, -0.01))


def test_finger_limits_allow_the_tolerance_and_no_more():
    travel = BAXTER.finger_travel_m
    assert fingers_within_limits(BAXTER, (travel + 0.9 * LIMIT_TOL_M, -travel - 0.9 * LIMIT_TOL_M))
    assert not fingers_within_limits(BAXTER, (travel + 1.1 * LIMIT_TOL_M, 0.0))
    assert not fingers_within_limits(BAXTER, (-1.1 * LIMIT_TOL_M, 0.0))


@pytest.mark.parametrize(("q", "contacts", "height", "reason"), [
    ((0.01, -0.01), (True, True), 0.08, ""),
    ((0.01, 0.01), (True, True), 0.08, "finger past limit"),  # checked before anything else
    ((0.01, -0.01), (True, False), 0.02, "dropped"),  # low, but a finger still touches it
    ((0.01, -0.01), (False, False), 0.02, "dropped"),  # low, no touch, but it had risen
    ((0.01, -0.01), (False, False), 0.005, "not lifted"),
    ((0.01, -0.01), (True, False), 0.08, "one finger"),
    ((0.01, -0.01), (False, False), 0.08, "no contact"),
])
def test_hold_failure_reasons_in_order(q, contacts, height, reason):
    assert hold_failure(BAXTER, q, contacts, height_m=height, min_height_m=0.05, moved_m=0.01) == reason


def test_no_contact_reason_is_the_callers():
    assert hold_failure(BAXTER, (0.0, 0.0), (False, False), height_m=1.0, min_height_m=0.5, moved_m=0.1,
                        no_contact="slipped") == "slipped"
