"""Hoffman's fluency metrics: reference timelines and the identities between them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinesym.collab.fluency import Activity, fluency, intersection, length, median_fluency, union
from kinesym.errors import InvalidParameterError


def test_strict_turn_taking_without_pauses_has_no_concurrency_and_no_delay():
    timeline = [Activity("robot", 0, 2), Activity("human", 2, 5), Activity("robot", 5, 6)]
    m = fluency(timeline)
    assert m.team_time_s == 6
    assert m.robot_idle_s == pytest.approx(3) and m.human_idle_s == pytest.approx(3)
    assert m.concurrent_activity == 0 and m.functional_delay_s == 0


def test_a_pause_before_the_other_agent_starts_is_functional_delay():
    # the robot finishes at 2, the human starts at 3.5: 1.5 s of handing on
    timeline = [Activity("robot", 0, 2), Activity("human", 3.5, 5)]
    m = fluency(timeline)
    assert m.functional_delay_s == pytest.approx(1.5)
    assert m.human_idle_s == pytest.approx(3.5) and m.robot_idle_s == pytest.approx(3)


def test_an_agents_own_pause_is_idle_time_not_functional_delay():
    timeline = [Activity("robot", 0, 2), Activity("robot", 3, 4)]
    m = fluency(timeline)
    assert m.functional_delay_s == 0
    assert m.robot_idle_s == pytest.approx(1) and m.human_idle_s == pytest.approx(4)


def test_fully_concurrent_work_is_concurrent_activity_one():
    m = fluency([Activity("robot", 0, 4), Activity("human", 0, 4)])
    assert m.concurrent_activity == 1 and m.human_idle_s == 0 and m.robot_idle_s == 0


def test_overlaps_within_one_agent_count_once_and_the_span_clips():
    m = fluency([Activity("human", 0, 3), Activity("human", 1, 2), Activity("robot", 2, 9)], t_end=6)
    assert m.team_time_s == 6
    assert m.human_idle_s == pytest.approx(3)
    assert m.concurrent_activity == pytest.approx(1 / 6)


intervals = st.lists(
    st.tuples(st.sampled_from(["human", "robot"]), st.floats(0, 20), st.floats(0, 5)),
    min_size=1, max_size=12,
)


@settings(max_examples=150, deadline=None)
@given(intervals)
def test_identities_between_the_metrics(raw):
    acts = [Activity(a, s, s + d) for a, s, d in raw]
    m = fluency(acts)
    H = [(x.start_s, x.end_s) for x in acts if x.actor == "human"]
    R = [(x.start_s, x.end_s) for x in acts if x.actor == "robot"]
    joint = length(H + R)
    assert joint == pytest.approx(length(H) + length(R) - intersection(H, R), abs=1e-9)
    both_idle = m.team_time_s - joint
    # functional delay is part of the time in which both agents are idle
    assert -1e-9 <= m.functional_delay_s <= both_idle + 1e-9
    assert 0.0 <= m.concurrent_activity <= 1.0
    assert m.human_idle_s >= -1e-9 and m.robot_idle_s >= -1e-9
    assert union(H) == sorted(union(H))


def test_medians_and_bad_input():
    a = fluency([Activity("robot", 0, 1), Activity("human", 2, 3)])
    b = fluency([Activity("robot", 0, 3), Activity("human", 0, 3)])
    c = fluency([Activity("robot", 0, 5)])
    med = median_fluency([a, b, c])
    assert med.team_time_s == 3
    assert set(med.to_dict()) == {"human_idle_s", "robot_idle_s", "concurrent_activity",
                                  "functional_delay_s", "team_time_s"}
    with pytest.raises(InvalidParameterError):
        Activity("dog", 0, 1)
    with pytest.raises(InvalidParameterError):
        Activity("robot", 2, 1)
    with pytest.raises(InvalidParameterError):
        Activity("robot", 0, np.nan)
    with pytest.raises(InvalidParameterError):
        median_fluency([])
