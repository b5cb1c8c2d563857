"""Physics: the pure ProMP (no IK anywhere in the reach) grasps objects at the table workspace's corners."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.pipeline import DemoConfig, Experiment
from kinesym.sim.world import Placement

#: A small table-workspace run: 18 demonstrations (the region's 4 corners + 14 stratified), 320×240.
CFG = DemoConfig(workspace="table", n_demos=18, n_trials=4, width=320, height=240, seed=1, model="promp")


@pytest.fixture(scope="module")
def table_run():
    exp = Experiment(CFG)
    demos = exp.collect()
    exp.fit(demos)
    yield exp, demos
    exp.close()


def test_demonstrations_cover_the_table_workspace(table_run):
    _, demos = table_run
    xy = np.array([(d.meta["placement"]["x"], d.meta["placement"]["y"]) for d in demos])
    assert len(demos) == CFG.n_demos  # every placement of the region is reachable and was demonstrated
    assert np.ptp(xy[:, 0]) >= 0.25 and np.ptp(xy[:, 1]) >= 0.7


@pytest.mark.parametrize("x, y, yaw, orientation", [
    (0.72, -0.61, 2.4, "horizontal"),   # far right corner
    (0.72, 0.06, -1.2, "vertical"),     # far left corner
    (0.52, -0.61, 0.9, "vertical"),     # near right corner, next to the robot's body
])
def test_pure_promp_grasps_at_the_corners(table_run, x, y, yaw, orientation):
    exp, _ = table_run
    row = exp.trial(Placement(x, y, yaw, orientation), "anywhere")
    assert row.reach_mode == "promp" and set(row.modes) == {"pure_promp"}  # no IK-corrected reach was run
    assert row.success, row.to_dict()
    assert row.grasp_error_m < 0.025
