"""An episode's fluency from its option log and the partner's actions (Hoffman 2019)."""

from __future__ import annotations

import pytest

from kinesym.collab.runner import OptionOutcome
from kinesym.pipeline.collab_episodes import episode_fluency


def _option(name: str, start: float, seconds: float) -> OptionOutcome:
    return OptionOutcome(name, True, "", seconds, {"t_start": start})


def _action(primitive: str, start: float, end: float | None) -> dict:
    return {"primitive": primitive, "target": "", "t_start": start, "t_end": end}


def test_robot_options_and_partner_task_primitives_make_the_timeline():
    outcomes = [_option("pick_green", 0.0, 4.0), _option("request_blue", 4.0, 3.0), _option("place_left_tray", 7.0, 3.0)]
    actions = [_action("reach", 2.0, 5.0), _action("idle", 5.0, 9.0), _action("place", 9.0, 11.0),
               _action("rest", 11.0, 12.0), _action("reach", 12.0, None)]
    m = episode_fluency(outcomes, actions)
    assert m.team_time_s == pytest.approx(11.0)  # the last task activity ends at 11 (rest and unfinished ones do not count)
    assert m.robot_idle_s == pytest.approx(11.0 - 7.0)  # the request's 3 s wait is idle
    assert m.human_idle_s == pytest.approx(11.0 - 5.0)  # reach 3 s + place 2 s; idling is not task work
    assert m.concurrent_activity == pytest.approx((2.0 + 1.0) / 11.0)  # [2, 4] pick+reach, [9, 10] place+place
    assert m.functional_delay_s == pytest.approx(2.0)  # [5, 7]: the partner ended, the robot started next


def test_a_gap_handed_from_one_agent_to_the_other_is_functional_delay():
    m = episode_fluency([_option("pick_green", 0.0, 2.0)], [_action("place", 3.5, 5.0)])
    assert m.functional_delay_s == pytest.approx(1.5) and m.team_time_s == pytest.approx(5.0)
    assert m.concurrent_activity == 0.0
