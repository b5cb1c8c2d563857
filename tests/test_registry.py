"""The one registry of named kinds: lookups, order, and the error an unknown name raises."""

from __future__ import annotations

import pytest

from kinesym.errors import DomainError, InvalidParameterError
from kinesym.registry import Registry


def test_lookup_order_and_membership():
    reg = Registry("colour", {"red": 1, "green": 2})
    assert reg["green"] == 2 and list(reg) == ["red", "green"] and len(reg) == 2
    assert "red" in reg and "blue" not in reg and dict(reg) == {"red": 1, "green": 2}


@pytest.mark.parametrize("name", ["blue", "", None, 3])
def test_unknown_names_raise_the_registrys_error_naming_the_choices(name):
    reg = Registry("tabletop task", {"sort": 1, "serve": 2}, error=DomainError)
    with pytest.raises(DomainError, match=r"unknown tabletop task .*; tabletop tasks are sort, serve"):
        reg[name]


def test_demo_tasks_are_a_registry():
    from kinesym.pipeline.tasks import TASKS

    assert list(TASKS) == ["object", "human"]
    with pytest.raises(InvalidParameterError, match="demo targets are object, human"):
        TASKS["car"]


def test_tabletop_tasks_are_a_registry():
    from kinesym.collab.tasks import TASKS, make_task

    assert list(TASKS) == ["sort", "serve"]
    assert make_task("serve", ("green", "blue"), "blue").targets == {"blue": "partner_tray"}
    assert make_task("sort", ("green",), "blue").targets == {"green": "left_tray"}
    with pytest.raises(DomainError, match="tabletop tasks are sort, serve"):
        make_task("dance", ("green",), "green")
    with pytest.raises(DomainError, match="serve colour"):
        make_task("serve", ("green",), "blue")
