"""Each kind of bad input raises its specific KinesymError, naming the argument."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import (
    ConditioningError,
    DemonstrationError,
    InvalidParameterError,
    ModelNotFittedError,
)
from kinesym.promp import ProMP


def _trajs(n=3, t=20, d=4):
    rng = np.random.default_rng(0)
    return [rng.normal(size=(t, d)) for _ in range(n)]


@pytest.mark.parametrize(
    ("trajs", "match"),
    [
        ([np.zeros((10, 3))], "at least 2"),
        ([], "at least 2"),
        ([np.zeros((10, 3)), np.zeros((2, 3))], "demo 1 has 2 steps"),
        ([np.zeros((10, 3)), np.zeros((10, 4))], "demo 1 has 4 dims"),
        ([np.zeros((10, 3)), np.zeros(10)], "shape"),
        ("not a list", "list"),
    ],
)
def test_malformed_demonstrations(trajs, match):
    with pytest.raises(DemonstrationError, match=match):
        ProMP(4).fit(trajs)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_demonstration_names_demo_step_and_dim(bad):
    trajs = _trajs()
    trajs[2][7, 3] = bad
    with pytest.raises(DemonstrationError, match="demo 2 has NaN or inf at step 7, dim 3"):
        ProMP(4).fit(trajs)


@pytest.mark.parametrize("durations", [[1.0, 2.0], [1.0, -1.0, 2.0], [1.0, np.nan, 2.0], [0.0, 1.0, 1.0]])
def test_bad_durations(durations):
    with pytest.raises(DemonstrationError, match="durations"):
        ProMP(4).fit(_trajs(), durations=durations)


@pytest.mark.parametrize(("kwargs", "match"), [({"n_basis": 0}, "n_basis"), ({"n_basis": -2}, "n_basis"),
                                               ({"ridge": -1.0}, "ridge"), ({"prior_strength": 0.0}, "prior_strength"),
                                               ({"width": 0.0}, "width")])
def test_bad_hyperparameters(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        ProMP(**kwargs)


def test_unfitted_model_refuses_to_predict():
    with pytest.raises(ModelNotFittedError):
        ProMP(3).condition([0], [1.0])
    with pytest.raises(ModelNotFittedError):
        ProMP(3).mean_trajectory([0.5])


@pytest.fixture(scope="module")
def fitted():
    return ProMP(4).fit(_trajs())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dims": [4], "values": [1.0]}, "out of range"),
        ({"dims": [-1], "values": [1.0]}, "out of range"),
        ({"dims": ["nope"], "values": [1.0]}, "not a dim name"),
        ({"dims": [0, 0], "values": [1.0, 1.0]}, "duplicates"),
        ({"dims": [], "values": []}, "empty"),
        ({"dims": [0, 1], "values": [1.0]}, "shape"),
        ({"dims": [0], "values": [[1.0], [2.0]], "phases": [0.1, 0.2, 0.3]}, "shape"),
        ({"dims": [0], "values": [np.nan]}, "NaN"),
        ({"dims": [0], "values": [1.0], "noise": 0.0}, "noise"),
        ({"dims": [0], "values": [1.0], "noise": -1e-3}, "noise"),
        ({"dims": [0, 1], "values": [1.0, 2.0], "noise": [1e-3]}, "noise"),
        ({"dims": [0], "values": [1.0], "phases": 1.5}, r"\[0, 1\]"),
        ({"dims": [0], "values": [1.0], "phases": np.nan}, "NaN"),
    ],
)
def test_bad_conditioning_requests(fitted, kwargs, match):
    with pytest.raises(ConditioningError, match=match):
        fitted.condition(**kwargs)


def test_bad_context_and_likelihood_requests(fitted):
    with pytest.raises(ConditioningError, match="shape"):
        fitted.condition_context([1.0, 2.0], dims=[0])
    with pytest.raises(ConditioningError, match="shape"):
        fitted.log_likelihood(np.zeros((5, 3)), dims=[0, 1])


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda m: ProMP(4, width="wide"), InvalidParameterError, "width"),
        (lambda m: ProMP(4).fit(_trajs(), durations=["a", "b", "c"]), DemonstrationError, "durations"),
        (lambda m: ProMP(4).fit(_trajs(), times=[["a"] * 20] * 3), DemonstrationError, "time stamps"),
        (lambda m: m.condition(None, [1.0]), ConditioningError, "dims"),
        (lambda m: m.log_likelihood([["a"] * 4] * 3), ConditioningError, "values"),
        (lambda m: m.condition([0], [1.0], phases="start"), ConditioningError, "phases"),
        (lambda m: m.mean_trajectory("end"), InvalidParameterError, "phases"),
        (lambda m: m.mean_velocity(0.5, duration="long"), InvalidParameterError, "duration"),
    ],
)
def test_wrongly_typed_arguments_raise_kinesym_errors(call, error, match):
    """Strings and None where numbers belong never escape as bare numpy ValueError/TypeError."""
    model = ProMP(4).fit(_trajs())
    with pytest.raises(error, match=match):
        call(model)


def test_values_whose_variance_overflows_are_rejected_not_fitted_to_nan():
    trajs = [t * 1e300 for t in _trajs()]
    with pytest.raises(DemonstrationError, match="too large"):
        ProMP(4).fit(trajs)
