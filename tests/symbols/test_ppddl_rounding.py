"""Probability rounding of the PPDDL writer never exceeds 1 and stays in (0, 1]."""

from __future__ import annotations

from decimal import Decimal

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinesym.errors import InvalidParameterError
from kinesym.planning.pddl_text import _fmt_prob, round_probabilities

probs = st.lists(st.floats(min_value=1e-9, max_value=1.0, allow_nan=False), min_size=1, max_size=12)


@settings(max_examples=300, deadline=None)
@given(probs, st.integers(min_value=1, max_value=6))
def test_rounded_probabilities_are_positive_and_sum_to_at_most_one(ps, digits):
    if len(ps) > 10**digits:
        return
    q = round_probabilities(ps, digits)
    written = [Decimal(_fmt_prob(k, digits)) for k in q]
    assert all(Decimal(0) < w <= Decimal(1) for w in written)
    assert sum(written) <= Decimal(1)
    unit = 10**digits
    if sum(ps) <= 1.0:
        # each written value within a few units of the last digit of the true one
        assert all(abs(k / unit - p) <= len(ps) / unit + 1e-12 for k, p in zip(q, ps, strict=True))


@settings(max_examples=100, deadline=None)
@given(probs)
def test_probabilities_that_sum_to_one_keep_summing_to_one(ps):
    total = sum(ps)
    q = round_probabilities([p / total for p in ps], 4)
    assert sum(q) == 10**4 or len(ps) > 10**4


def test_known_cases():
    assert round_probabilities([1 / 3, 1 / 3, 1 / 3], 2) == [34, 33, 33]
    assert round_probabilities([0.8], 4) == [8000]
    # inputs summing past 1 (what a buggy learner may produce) are renormalized
    assert sum(round_probabilities([0.7, 0.6], 3)) == 1000
    # a tiny outcome keeps the smallest representable probability
    assert round_probabilities([0.99999, 1e-7], 3) == [999, 1]
    assert _fmt_prob(10**4, 4) == "1" and _fmt_prob(50, 4) == "0.005"


def test_bad_probabilities_raise():
    with pytest.raises(InvalidParameterError, match="digits"):
        round_probabilities([0.5], 0)
    with pytest.raises(InvalidParameterError, match=r"\(0, 1\]"):
        round_probabilities([0.0, 0.5], 3)
