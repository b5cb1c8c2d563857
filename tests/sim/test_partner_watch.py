"""The chest camera watching the articulated partner perform a primitive at the collab table."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.collab.watch import (
    load_watched,
    perceive_glove,
    perceive_objects,
    save_watched,
    watch_motions,
)
from kinesym.errors import InvalidParameterError, ModelFileError
from kinesym.sim.partner_primitives import TARGET_KIND, PartnerTable, sample_primitive
from kinesym.sim.partner_watch import WatchScene


@pytest.fixture(scope="module")
def scene():
    with WatchScene("baxter", width=160, height=120) as s:
        yield s


@pytest.fixture(scope="module")
def watched(scene):
    rng = np.random.default_rng(3)
    table = PartnerTable.sample(rng, scene.reachable)
    prim = sample_primitive(rng, "place", table, scene.rest, speed_range=(1.5, 1.6), delay_range=(0.15, 0.2))
    return prim, table, scene.watch(prim, table, perceive_glove, perceive_objects=perceive_objects, hold_s=0.1)


def test_watched_place_sees_the_glove_and_the_objects(watched):
    prim, table, m = watched
    seen = ~np.isnan(m.glove[:, 0])
    assert seen.mean() >= 0.8
    # the camera sees the glove's near surface: a few cm from the palm point, never far
    assert np.max(np.linalg.norm(m.glove[seen] - m.truth[seen], axis=1)) < 0.07
    # the hand went where the primitive says: the tray's placement point, carrying the object
    assert np.linalg.norm(m.truth[-1] - table.trays[m.target]) < 0.08
    assert prim.holding not in m.targets.objects  # the object in the hand is no reach target
    for color, xyz in m.targets.objects.items():
        assert np.linalg.norm(xyz[:2] - table.objects[color][:2]) < 0.04  # perceived centres
    assert m.phase[0] == 0.0 and m.phase[-1] == 1.0


def test_watched_file_round_trip_and_bad_input(scene, watched, tmp_path):
    ms = [watched[2]]
    assert ms[0].target in ms[0].targets.of_kind(TARGET_KIND["place"])
    path = save_watched(tmp_path / "w.npz", ms)
    back = load_watched(path)
    np.testing.assert_array_equal(back[0].glove, ms[0].glove)
    assert back[0].label == ms[0].label
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(ModelFileError):
        load_watched(tmp_path / "bad.npz")
    with pytest.raises(InvalidParameterError):
        watch_motions(scene, ("dance",), 1)
    with pytest.raises(InvalidParameterError):
        scene.watch(watched[0], watched[1], perceive_glove, frame_hz=60.0)
