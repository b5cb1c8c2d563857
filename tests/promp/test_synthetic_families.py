"""The two-family generator: a sharp swivel switch across the table, a fixed object height."""

from __future__ import annotations

import numpy as np

from kinesym.promp.synthetic import object_state
from kinesym.promp.synthetic_families import (
    SWITCH_Y,
    SWIVEL_JOINT,
    two_family_demos,
    two_family_goal,
)


def test_the_swivel_switches_sharply_at_the_line_and_nothing_else_does() -> None:
    left = two_family_goal(object_state(np.array([0.6, SWITCH_Y + 0.02, -0.1]), 0.3))
    right = two_family_goal(object_state(np.array([0.6, SWITCH_Y - 0.02, -0.1]), 0.3))
    assert left[SWIVEL_JOINT] > 0.85 and right[SWIVEL_JOINT] < -0.85  # 4 cm apart: opposite families
    others = np.delete(np.arange(7), SWIVEL_JOINT)
    assert np.max(np.abs(left[others] - right[others])) < 0.25  # the rest moves smoothly (< 0.15 rad per 4 cm)


def test_demos_hold_both_families_and_noise_only_heights() -> None:
    demos = two_family_demos(24, seed=1, steps=(20, 30))
    families = np.array([d.meta["family"] for d in demos])
    assert 0 < families.sum() < families.size
    end_swivel = np.array([d.joints[-1, SWIVEL_JOINT] for d in demos])
    np.testing.assert_array_equal(end_swivel > 0, families == 1)
    heights = np.array([d.object_state[[2, 5, 8]] for d in demos])
    assert heights.std() < 0.01  # a fixed height plus sensor noise
