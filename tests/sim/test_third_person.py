"""The third-person view shows the robot and the partner's whole body."""

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.sim.human import Human
from kinesym.sim.third_person import MIN_SIZE, third_person_camera
from kinesym.sim.world import World


def test_view_frames_robot_and_whole_partner():
    with World("baxter", dt=1.0 / 120.0) as world:
        human = Human(world)
        cam = third_person_camera()
        frame, seg = cam.render(world.client, segmentation=True)
        assert frame.rgb.shape == (MIN_SIZE[1], MIN_SIZE[0], 3)
        assert (seg == world.robot.body).sum() > 2000
        rows = np.nonzero((seg == human.body).any(axis=1))[0]
        cols = np.nonzero((seg == human.body).any(axis=0))[0]
        # head to foot inside the frame, not cut at an edge
        assert rows.size and rows.min() > 0 and rows.max() < seg.shape[0] - 1
        assert cols.min() > 0 and cols.max() < seg.shape[1] - 1
        assert rows.max() - rows.min() > 0.4 * seg.shape[0]


def test_view_refuses_small_frames():
    with pytest.raises(InvalidParameterError):
        third_person_camera(160, 120)
