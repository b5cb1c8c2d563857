"""The collab episode log: one OptionOutcome per executed option, written as the report's records."""

from __future__ import annotations

from kinesym.collab.runner import OptionOutcome
from kinesym.pipeline.collab import CollabEpisode


def test_outcome_record_keys_in_order_with_the_option_specific_entries():
    passed = OptionOutcome("pass_to_robot", True, "", 1.25, {"passed": "green"})
    assert list(passed.to_dict()) == ["option", "success", "reason", "passed", "seconds"]
    failed = OptionOutcome("pick_blue", False, "not lifted", 4.0)
    assert failed.to_dict() == {"option": "pick_blue", "success": False, "reason": "not lifted", "seconds": 4.0}


def test_episode_report_flattens_its_outcomes():
    outcomes = [OptionOutcome("pick_green", True, "", 3.5), OptionOutcome("give", False, "hand did not close", 2.0)]
    ep = CollabEpisode("sort", 7, {}, ["pick_green", "give"], 0.5, False, "option failed", ["pick_green", "give"],
                       outcomes, 9.0)
    d = ep.to_dict()
    assert d["outcomes"] == [o.to_dict() for o in outcomes]
    assert list(d)[8:10] == ["outcomes", "seconds"] and d["seconds"] == 9.0
    assert d["contacts_outside_exchange"] == 0 and d["partner_actions"] == [] and d["requests"] == []
