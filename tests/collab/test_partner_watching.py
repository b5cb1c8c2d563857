"""The robot watching its partner: the camera track, actions cut from it, and recognition by folds."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.collab.partner_watching import (
    ActionRecognition,
    GloveTrack,
    TableKnowledge,
    recognise_by_folds,
    watched_actions,
)
from kinesym.collab.recognition_eval import FRACTIONS
from kinesym.errors import InvalidParameterError
from kinesym.sim.collab_scene import CollabScene, Layout
from kinesym.sim.partner_primitives import DEFAULT_REST, PartnerTable, sample_primitive
from kinesym.sim.partner_watch import path_motion


def _episodes(n_episodes: int, per_episode: int, seed: int = 0):
    """Synthetic watched motions (planned palm paths + 5 mm noise), a few primitives per 'episode'."""
    rng = np.random.default_rng(seed)
    out = []
    for e in range(n_episodes):
        for k in range(per_episode):
            name = ("reach", "place", "idle")[k % 3]
            table = PartnerTable.sample(rng)
            prim = sample_primitive(rng, name, table, np.array(DEFAULT_REST))
            out.append((e, path_motion(prim, table, noise_m=0.005, seed=100 * e + k)))
    return out


def test_folds_recognise_held_out_episodes_in_input_order():
    watched = _episodes(8, 6)
    result = recognise_by_folds(watched)
    assert [a.motion for a in result.actions] == [m for _, m in watched]  # one answer per motion, same order
    acc = result.accuracy()
    assert acc["1.0"] >= 0.9 and acc["0.1"] <= acc["1.0"]
    assert set(result.n_trained) == {"reach", "place", "idle"}
    assert sum(result.n_trained.values()) == len(watched)  # each motion trains exactly the folds it is not in
    assert result.ms_per_frame is not None and result.ms_per_frame > 0


def test_a_fold_without_training_actions_counts_as_wrong_not_missing():
    watched = _episodes(1, 3)  # one episode: fold 1 has no test, fold 0 nothing to train on
    result = recognise_by_folds(watched)
    assert len(result.actions) == 3 and result.skipped
    assert all(a.recognised_as == "none" and a.recognised_at_fraction is None for a in result.actions)
    assert result.accuracy()["1.0"] == 0.0
    with pytest.raises(InvalidParameterError):
        recognise_by_folds(watched, n_folds=1)


def test_recognised_at_is_where_the_final_answer_starts_to_stand():
    m = _episodes(1, 1)[0][1]
    answers = [(None, None)] * 3 + [("place", "x")] * 2 + [("reach", "a")] * 5
    rec = ActionRecognition(0, m, answers)
    assert rec.recognised_as == "reach" and rec.recognised_at_fraction == FRACTIONS[5]
    assert ActionRecognition(0, m, [("idle", "none")] * 10).recognised_at_fraction == FRACTIONS[0]


def test_the_camera_track_is_cut_into_the_partners_actions():
    with CollabScene(Layout.random(3, n_far=0), robot="baxter", width=160, height=120) as scene:
        track = GloveTrack(scene.colors)
        scene.watch_partner(track, hz=15.0)
        t0 = scene.partner.clock
        scene.step(int(round(0.5 / scene.world.dt)))  # the partner still, then it moves
        arm = scene.partner.arm
        target = scene.layout.hand
        action = arm.start("idle", "", arm.idle(0.6, wave_to=np.asarray(target) + [0.25, 0.0, 0.0]))
        scene.step(int(round(1.0 / scene.world.dt)))
        scene.watch_partner(None)
        n = len(track.t)
        scene.step(30)
        assert len(track.t) == n  # stopped
    assert abs(n - 1.5 * 15.0) <= 2  # 15 frames a second of simulated time
    assert np.isfinite(np.asarray(track.glove)).all(axis=1).mean() > 0.8  # the glove is in view
    assert all(set(o) <= set(track.objects[0]) | set(scene.colors) for o in track.objects)
    track.t0 = t0
    row = {"primitive": "idle", "target": "", "t_start": action.t_start - t0,
           "t_end": action.t_start - t0 + 0.8}
    table = TableKnowledge({"partner_tray": np.zeros(3)})
    cut = watched_actions(track, [row, {**row, "t_end": None}], table, episode=4)
    assert len(cut) == 1  # an unfinished action is not cut
    e, motion, back = cut[0]
    assert e == 4 and back is row and motion.primitive == "idle" and motion.target == "none"
    assert motion.t[0] >= 0.0 and motion.t[-1] <= 0.8 + 0.2 + 0.2 + 1e-9
    assert motion.phase[0] == 0.0 and motion.phase[-1] == 1.0
