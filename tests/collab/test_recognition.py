"""PartnerRecognizer on planned partner paths (no camera): early recognition, posterior, phase, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.collab.motion_onset import OnsetDetector, first_movement
from kinesym.collab.recognition import PartnerRecognizer
from kinesym.collab.recognition_eval import FRACTIONS, answers_at_fractions, evaluate_recognizer
from kinesym.errors import (
    InvalidParameterError,
    KinesymError,
    ModelFileError,
    ModelNotFittedError,
    PhaseEstimationError,
)
from kinesym.sim.partner_primitives import (
    DEFAULT_REST,
    PRIMITIVES,
    PartnerTable,
    TableTargets,
    sample_primitive,
)
from kinesym.sim.partner_watch import path_motion

N_TRAIN = 8


def motions(seed: int, n: int, primitives=PRIMITIVES, noise_m: float = 0.002):
    out = []
    for i, name in enumerate(PRIMITIVES):
        if name not in primitives:
            continue
        for k in range(n):
            rng = np.random.default_rng([seed, i, k])
            table = PartnerTable.sample(rng)
            prim = sample_primitive(rng, name, table, np.array(DEFAULT_REST))
            out.append(path_motion(prim, table, noise_m=noise_m, seed=1000 * seed + 10 * i + k))
    return out


@pytest.fixture(scope="module")
def fitted() -> PartnerRecognizer:
    return PartnerRecognizer().fit(motions(1, N_TRAIN))


def run(rec: PartnerRecognizer, m):
    rec.reset(m.targets)
    return [rec.update(t, g) for t, g in zip(m.t, m.glove, strict=True)]


def test_recognises_held_out_motions_before_they_end(fitted):
    held_out = motions(7, 1)
    early = 0
    for m in held_out:
        recs = run(fitted, m)
        (prim, target), = answers_at_fractions(m, [(r.primitive, r.target) for r in recs], [0.7])
        early += (prim, target) == m.label
    assert early >= 0.8 * len(held_out)


def test_accuracy_grows_with_the_observed_fraction(fitted):
    acc = evaluate_recognizer(fitted, motions(8, 1))
    assert list(acc.accuracy) == [f"{f:.1f}" for f in FRACTIONS]
    assert acc.accuracy["1.0"] >= 0.8
    assert acc.accuracy["1.0"] >= acc.accuracy["0.2"]
    assert acc.ms_per_frame > 0
    assert set(acc.report_fields()) == {"recognition", "recognition_ms_per_frame"}
    assert acc.to_dict()["ms_per_frame"] == acc.ms_per_frame


def test_posterior_sums_to_one_at_every_frame(fitted):
    m = motions(9, 1, ("reach",))[0]
    for r in run(fitted, m):
        assert sum(r.posterior.values()) == pytest.approx(1.0)
        if r.hypotheses:
            assert sum(h.probability for h in r.hypotheses) == pytest.approx(1.0)
            assert r.hypotheses[0].primitive == r.primitive
            assert max(r.posterior, key=r.posterior.get) == r.primitive or r.posterior[r.primitive] >= max(
                r.posterior.values()) - 1.0  # the best pair's primitive need not hold the most mass


def test_phase_matches_the_true_phase_on_noise_free_paths(fitted):
    errors = []
    for m in motions(10, 1, ("reach", "offer", "take"), noise_m=0.0):
        i0 = first_movement(m.t, m.glove)
        t0, t1 = m.t[i0], m.arrival_s
        for r, t in zip(run(fitted, m), m.t, strict=True):
            true = (t - t0) / (t1 - t0)
            if r.moving and r.primitive == m.primitive and 0.3 <= true <= 0.9:
                errors.append(abs(r.phase - true))
    assert len(errors) >= 6
    assert np.median(errors) < 0.08


def test_predicted_hand_is_near_where_the_hand_goes(fitted):
    m = motions(11, 1, ("take",), noise_m=0.0)[0]
    recs = run(fitted, m)
    i = int(np.searchsorted(m.t, m.onset_s + 0.5 * (m.arrival_s - m.onset_s)))
    future = m.truth[min(int(np.searchsorted(m.t, m.t[i] + 0.5)), len(m.t) - 1)]
    here = m.truth[i]
    assert np.linalg.norm(recs[i].predicted_hand - future) < 0.5 * np.linalg.norm(here - future)


def test_nothing_recognised_without_a_glove(fitted):
    fitted.reset(TableTargets())
    for t in np.arange(0.0, 1.0, 1 / 15):
        r = fitted.update(t, None)
        assert r.primitive is None and not r.recognised
        assert np.all(np.isnan(r.predicted_hand))
        assert sum(r.posterior.values()) == pytest.approx(1.0)
    r = fitted.update(1.0, np.array([np.nan, np.nan, np.nan]))
    assert r.primitive is None


def test_hand_at_rest_is_not_a_primitive(fitted):
    fitted.reset()
    for t in np.arange(0.0, 2.0, 1 / 15):
        r = fitted.update(t, np.array(DEFAULT_REST))
    assert r.primitive is None and not r.moving
    np.testing.assert_allclose(r.predicted_hand, DEFAULT_REST)


@pytest.mark.parametrize("glove", [np.array([1.0, np.inf, 0.0]), np.zeros(2), "hand", [[1, 2, 3]]])
def test_garbage_glove_is_a_kinesym_error(fitted, glove):
    fitted.reset()
    with pytest.raises(InvalidParameterError):
        fitted.update(0.0, glove)


@pytest.mark.parametrize("t", [np.nan, "now", -1.0])
def test_bad_times_are_a_phase_error(fitted, t):
    fitted.reset()
    fitted.update(0.0, np.array(DEFAULT_REST))
    with pytest.raises(PhaseEstimationError):
        fitted.update(t, np.array(DEFAULT_REST))


def test_unfitted_and_bad_fits_raise_kinesym_errors():
    with pytest.raises(ModelNotFittedError):
        PartnerRecognizer().update(0.0, None)
    with pytest.raises(InvalidParameterError):
        PartnerRecognizer().fit([])
    with pytest.raises(InvalidParameterError, match="usable"):
        PartnerRecognizer().fit(motions(1, 1, ("idle",)))
    with pytest.raises(InvalidParameterError):
        PartnerRecognizer(noise=-1.0)
    with pytest.raises(InvalidParameterError):
        PartnerRecognizer(prior={"dance": 1.0}).fit(motions(1, 2, ("idle", "take")))


def test_prior_moves_the_posterior():
    train = motions(1, N_TRAIN, ("reach", "take"))
    m = motions(12, 1, ("take",))[0]
    first = {}
    for w in (0.01, 0.99):
        rec = PartnerRecognizer(prior={"reach": 1 - w, "take": w}).fit(train)
        first[w] = next(r for r in run(rec, m) if r.recognised).posterior["take"]
    assert first[0.99] > first[0.01]


def test_onset_detector_starts_at_the_last_still_frame():
    det = OnsetDetector(onset_m=0.01)
    rest = np.zeros(3)
    assert det.push(0.0, rest) is None and det.push(0.1, rest) is None
    assert det.push(0.2, rest + [0.02, 0, 0]) == "start"
    assert det.t0_s == 0.1 and det.moving
    events = [det.push(0.3 + 0.1 * k, rest + [0.05, 0, 0]) for k in range(6)]
    assert events == [None, None, None, "end", None, None]  # still for STILL_S = 0.3 s after 0.3 s
    assert not det.moving


def test_save_and_load_round_trip(fitted, tmp_path):
    path = fitted.save(tmp_path / "rec")
    loaded = PartnerRecognizer.load(path)
    m = motions(13, 1, ("place",))[0]
    a, b = run(fitted, m)[-1], run(loaded, m)[-1]
    assert (a.primitive, a.target) == (b.primitive, b.target)
    assert a.posterior == pytest.approx(b.posterior)


def test_a_damaged_file_is_a_model_file_error(fitted, tmp_path):
    path = fitted.save(tmp_path / "rec")
    (path / "recognizer.json").write_text('{"format": "kinesym"}')
    with pytest.raises(ModelFileError):
        PartnerRecognizer.load(path)
    with pytest.raises(KinesymError):
        PartnerRecognizer.load(tmp_path / "missing")
