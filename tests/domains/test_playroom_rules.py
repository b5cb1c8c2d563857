"""The Playroom's rules, the hand-made 13-option plan and determinism."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.domains.playroom import CRY, LIGHT, MUSIC, ON, offset_index
from kinesym.errors import DomainError

PLAN = ["move_hand_light", "move_eye_light", "interact_light", "move_hand_green", "move_eye_green",
        "interact_green", "move_hand_light", "move_eye_light", "interact_light", "move_marker_bell",
        "move_hand_ball", "move_eye_ball", "interact_ball"]


@pytest.mark.parametrize("seed", range(5))
def test_the_hand_made_13_option_plan_makes_the_monkey_cry(seed):
    env = make_domain("playroom")
    s = env.reset(seed)
    assert s.shape == (33,) and s[MUSIC] == s[LIGHT] == s[CRY] == 0
    for option in PLAN[:-1]:
        s, _, done, _ = env.step(option)
        assert not done
    s, reward, done, _ = env.step(PLAN[-1])
    assert done and env.is_goal(s) and reward == 0.0


def test_moves_end_near_the_object_and_buttons_need_the_light():
    env = make_domain("playroom")
    env.reset(3)
    s, reward, _, info = env.step("move_hand_green")
    i = offset_index("hand", "green")
    assert abs(s[i]) <= ON and abs(s[i + 1]) <= ON and reward == -info["steps"] < 0
    assert not env.available(s)[env.option_index("interact_green")]  # the eye is elsewhere
    env.step("move_eye_green")
    s, *_ = env.step("interact_green")
    assert s[MUSIC] == 0  # the light is off: the button does nothing
    with pytest.raises(DomainError):
        env.step("interact_light")  # hand and eye are not on the switch


def test_same_seed_same_episode():
    a, b = make_domain("playroom"), make_domain("playroom")
    np.testing.assert_array_equal(a.reset(11), b.reset(11))
    steps = 0
    for k in range(200):
        sa, _, _, info = a.step(k % 15)
        sb, *_ = b.step(k % 15)
        steps += info["steps"]
        np.testing.assert_array_equal(sa, sb)
    assert steps >= 200  # every option runs at least one primitive step
