"""The end-to-end job, small: 4 demonstrations through real perception, ProMP and physics."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import UnreachableTarget
from kinesym.pipeline import DemoConfig, Experiment, conditioned_joints, plan_reach
from kinesym.promp import load_demonstrations, save_demonstrations
from kinesym.sim.robot import top_down_quaternion
from kinesym.sim.world import Placement

CFG = DemoConfig(n_demos=4, n_trials=2, width=320, height=240, seed=3)


@pytest.fixture(scope="module")
def taught():
    exp = Experiment(CFG)
    demos = exp.collect()
    exp.fit(demos)
    yield exp, demos
    exp.close()


def test_demonstrations_have_the_paper_16d_layout(taught):
    exp, demos = taught
    robot = exp.world.robot
    assert len(demos) == CFG.n_demos
    for demo in demos:
        y = demo.as_array()
        assert y.shape == (demo.t.size, 16)  # [centroid, g1, g2 | q1..q7], eq. 4
        assert demo.object_state.shape == (9,)  # perceived once, before the reach
        assert np.all(np.diff(demo.t) > 0)
        assert np.all(demo.joints >= robot.lower - 1e-6) and np.all(demo.joints <= robot.upper + 1e-6)
        # the recorded hand ends on the teacher's grasp target, and the teacher's grasp held
        assert np.linalg.norm(demo.extra["grasp_point"][-1] - demo.meta["target"]) < 2e-3
        assert demo.meta["grasp"]["success"], demo.meta["grasp"]
    assert {d.meta["placement"]["orientation"] for d in demos} == {"vertical", "horizontal"}


def test_demonstrations_survive_the_npz_round_trip(taught, tmp_path):
    _, demos = taught
    path = save_demonstrations(tmp_path / "demos.npz", demos)
    back = load_demonstrations(path)
    assert len(back) == len(demos)
    for a, b in zip(demos, back, strict=True):
        np.testing.assert_allclose(a.as_array(), b.as_array())
        assert b.meta["placement"] == a.meta["placement"]


def test_conditioning_on_a_demonstrated_state_returns_to_its_grasp(taught):
    exp, demos = taught
    for demo in demos:
        q = conditioned_joints(exp.promp, exp.task.demo_context(demo), n_steps=50)
        end = exp.world.robot.fk(np.clip(q[-1], exp.world.robot.lower, exp.world.robot.upper))[0]
        assert np.linalg.norm(end - demo.meta["target"]) < 0.01


def test_a_novel_placement_is_reached_with_the_ik_correction(taught):
    exp, _ = taught
    exp.cfg = exp.task.cfg = replace(CFG, ik_correction=True)
    try:
        row = exp.object_trial(Placement(0.64, -0.29, 0.3, "horizontal"), "inside")
    finally:
        exp.cfg = exp.task.cfg = CFG
    assert row.reason == "" and row.success and row.reach_mode == "promp+ik", row
    assert row.modes["corrected"].grasp_error_m < 3e-3  # hand on the perceived grasp target
    assert row.modes["pure_promp"].grasp_error_m < 0.05  # the ProMP alone from 4 demos: a few cm
    assert row.to_dict()["success"] == row.modes["corrected"].success


def test_unreachable_placements_raise_and_are_reported(taught):
    exp, demos = taught
    with pytest.raises(UnreachableTarget):
        plan_reach(exp.world.robot, exp.promp, exp.task.demo_context(demos[0]), np.array([1.4, 0.3, -0.18]),
                   top_down_quaternion(np.pi), correction=True)
    row = exp.object_trial(Placement(1.0, 0.35, 0.0, "vertical"), "outside")
    assert not row.success and row.failure_reason  # the pure ProMP reach ran (no IK) and missed
    exp.cfg = exp.task.cfg = replace(CFG, ik_correction=True)
    try:
        row = exp.object_trial(Placement(1.0, 0.35, 0.0, "vertical"), "outside")
    finally:
        exp.cfg = exp.task.cfg = CFG
    assert not row.success and row.reason.startswith("UnreachableTarget") and not row.modes


def test_human_reach_lands_on_the_perceived_hand():
    exp = Experiment(DemoConfig(target="human", n_demos=4, n_trials=1, width=320, height=240, seed=1))
    try:
        exp.fit(exp.collect())
        row = exp.human_trial(np.array([0.64, -0.28, 0.05]), "inside")
    finally:
        exp.close()
    assert row.success and row.reach_mode == "promp", row
    assert row.modes["pure_promp"].grasp_error_m < 0.02
    assert row.modes["pure_promp"].true_hand_error_m < 0.05  # the perceived hand is its front surface


def test_cli_demo_writes_the_report_and_figures(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["demo", "--demos", "3", "--trials", "2", "--width", "160", "--height", "120",
                 "--out", str(out), "--json", "--seed", "2"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    report = json.loads((out / "report.json").read_text())
    for key in ("n_demos", "success_rate", "seconds", "trials"):
        assert key in report
    assert summary["n_trials"] == len(report["trials"]) == 2
    assert report["reach_mode"] == summary["reach_mode"] == "promp" and report["correction"] is False
    for trial in report["trials"]:
        assert {"position", "orientation", "yaw", "success", "grasp_error_m", "reason"} <= set(trial)
        assert trial["orientation"] in ("vertical", "horizontal") and len(trial["position"]) == 3
        assert "corrected" not in trial  # no IK-corrected reach unless --ik-correction
        if "pure_promp" in trial:
            assert trial["success"] == trial["pure_promp"]["success"]
    for name in ("demos.png", "grasp.png", "trials.png", "frames.png", "demos.npz", "promp.npz"):
        assert (out / name).stat().st_size > 0


def test_figures_do_not_depend_on_the_first_trial_succeeding(taught):
    exp, _ = taught
    exp.strip, exp.example = [], None
    row = exp.object_trial(Placement(1.05, 0.40, 0.0, "vertical"), "outside", record=True)  # out of view
    assert not row.success and not row.modes and not exp.strip  # nothing executed: the next trial records the strip
    exp.example = None
    exp.ensure_example()  # nothing perceived in any trial: the figures use a demonstrated placement
    frame, obs = exp.example
    assert obs.color == "green" and obs.mask.shape == frame.shape and np.all(np.isfinite(obs.state9()))
