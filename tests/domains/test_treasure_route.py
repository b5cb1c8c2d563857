"""The Treasure Game: the intended route reaches the goal; geometry and API contracts."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.domains import treasure_level as lv
from kinesym.errors import DomainError

# flip a handle, through the opened door, down the ladder, flip the other handle, take the
# key, drop and climb down to the bolt, unlock it, take the gold through the third door,
# climb and jump back to the top (DOMAINS.md).
ROUTE = [
    "down_ladder", "go_left", "interact", "go_right", "go_right", "down_ladder", "go_right", "interact",
    "go_left", "go_left", "down_left", "jump_left", "jump_left", "go_left", "go_right", "down_right",
    "go_left", "down_ladder", "go_left", "interact", "go_right", "go_right", "jump_right", "jump_right",
    "jump_right", "go_right", "go_left", "down_left", "down_left", "down_left", "go_left", "up_ladder",
    "go_right", "jump_right", "jump_right", "go_right", "go_right", "interact", "go_left", "up_ladder",
    "go_left", "up_ladder",
]


def cell(s):
    return lv.cell_of(s[0] * lv.WIDTH_PX, s[1] * lv.HEIGHT_PX)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_scripted_route_reaches_the_goal(seed):
    env = make_domain("treasure")
    s = env.reset(seed)
    assert cell(s) == lv.START and not env.is_goal(s)
    done, executed = False, 0
    for option in ROUTE:
        while True:
            assert env.available(s)[env.option_index(option)], (option, cell(s))
            s, reward, done, info = env.step(option)
            executed += 1
            assert reward < 0
            # a handle flip fails with probability 0.2: interact again until it flips
            if option == "interact" and cell(s) != lv.BOLT and not info["flipped"]:
                continue
            break
    assert done and env.is_goal(s)
    assert cell(s)[1] == 0
    assert executed >= len(ROUTE) == 42


def test_handles_are_coupled_and_flips_fail_about_one_time_in_five():
    env = make_domain("treasure")
    flips, trials = 0, 400
    for seed in range(trials):
        env.reset(seed)
        for option in ("down_ladder", "go_left"):
            env.step(option)
        s, _, _, info = env.step("interact")
        flips += info["flipped"]
        up = (s[2] >= 0.5, s[3] >= 0.5)
        assert up in ((True, False), (False, True))  # exactly one handle is up
        assert all(0.0 <= a <= 0.15 or 0.85 <= a <= 1.0 for a in s[2:4])
    assert 0.72 < flips / trials < 0.88


def test_walk_stops_before_a_closed_door_and_options_are_unavailable_on_walls():
    env = make_domain("treasure")
    s = env.reset(0)
    avail = dict(zip(env.options, env.available(s), strict=True))
    assert avail["down_ladder"] and not avail["go_left"] and not avail["jump_right"]
    env.step("down_ladder")
    s, *_ = env.step("go_right")  # from the ladder foot: door 1 closed at the start
    assert cell(s) == (8, 1)
    with pytest.raises(DomainError, match="not available"):
        env.step("go_right")


def test_step_accepts_names_and_indices_and_rejects_unknown_options():
    a, b = make_domain("treasure"), make_domain("treasure")
    a.reset(5), b.reset(5)
    sa, *_ = a.step("down_ladder")
    sb, *_ = b.step(a.options.index("down_ladder"))
    np.testing.assert_array_equal(sa, sb)
    with pytest.raises(DomainError, match="unknown option"):
        a.step("fly")
    with pytest.raises(DomainError, match="shape"):
        a.available(np.zeros(3))
