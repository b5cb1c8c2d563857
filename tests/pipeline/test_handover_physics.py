"""Short physical handovers in each direction, the online loop's contracts, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import InvalidParameterError, KinesymError, ObjectNotFound
from kinesym.pipeline.handover import InteractionController, locate_glove
from kinesym.pipeline.handover_run import HandoverConfig, motions, run_trial, teach
from kinesym.sim.handover_sim import EpisodeConfig, HandoverScene
from kinesym.sim.handover_teacher import TeacherController


@pytest.fixture(scope="module")
def scene():
    sc = HandoverScene.create("baxter", width=160, height=120)
    yield sc
    sc.close()


@pytest.fixture(scope="module")
def models(scene):
    """A model per direction from 4 demonstrations each (the smallest the run accepts)."""
    return {d: teach(scene, HandoverConfig(n_demos=4, n_trials=1, directions=(d,)), d) for d in ("give", "take")}


@pytest.fixture(scope="module")
def take_model(models):
    return models["take"]


@pytest.mark.parametrize("direction", ["give", "take"])
def test_taught_handover_succeeds_by_physics(scene, direction):
    motion = motions(HandoverConfig(seed=5), direction, 1, unseen=True)[0]
    log = scene.run(direction, motion, TeacherController(motion), locate_glove)
    assert log.success, log.reason
    assert log.exchange_s is not None and log.min_human_distance_m > 0.0
    holder = [row.by_human for row in log.samples] if direction == "give" else [row.by_robot for row in log.samples]
    assert holder[-1] and not holder[0]  # the receiver holds it at the end, not at the start
    assert min(row.z for row in log.samples) > -0.2  # never below the table top


@pytest.mark.parametrize("direction", ["give", "take"])
def test_interaction_promp_handover_succeeds(scene, models, direction):
    motion = motions(HandoverConfig(seed=11), direction, 1, unseen=True)[0]
    result, log = run_trial(scene, HandoverConfig(n_demos=4), models[direction], motion, "interaction_promp")
    assert result.success, result.reason
    assert result.phase_error is not None and result.phase_error < 0.15
    assert result.min_human_distance_m > 0.0
    assert len(log.frames) >= 10 and all(b - a < 1 / 15 + 1e-6 for a, b in zip(
        [f[0] for f in log.frames], [f[0] for f in log.frames[1:]], strict=False))  # >= 15 Hz while watching


def test_blended_command_has_no_jumps(scene, take_model):
    ctrl = InteractionController(take_model.promp, take_model.goal_offset)
    motion = motions(HandoverConfig(seed=12), "take", 1, unseen=True)[0]
    scene.run("take", motion, ctrl, locate_glove, config=EpisodeConfig())
    t = np.arange(0.0, ctrl.ref.t[-1], 1 / 240)
    q = np.array([ctrl.command(tk)[0] for tk in t])
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.02  # rad per 1/240 s: no step in the last plan
    assert len([r for r in ctrl.records if r.phase is not None]) >= 5


def test_no_glove_in_view_raises(scene):
    scene.world.clear()
    scene.human.reset_pose()
    scene.human.set_hand(np.array([1.0, -0.25, 0.30]))  # raised above the camera's view
    frame = scene.camera.render(scene.world.client)
    with pytest.raises(ObjectNotFound):
        locate_glove(frame)


def test_runs_of_one_motion_share_the_persons_path_and_play_the_same(scene):
    """The modes compared on one motion reuse the person's planned path; a run with the reused
    path is the same episode as the run that planned it."""
    motion = motions(HandoverConfig(seed=7), "take", 1, unseen=True)[0]
    first = scene.run("take", motion, TeacherController(motion), locate_glove)
    path = scene._last_path
    again = scene.run("take", motion, TeacherController(motion), locate_glove)
    assert scene._last_path is path
    assert (again.success, again.exchange_s, again.end_s) == (first.success, first.exchange_s, first.end_s)
    np.testing.assert_array_equal(np.array([f[2] for f in again.frames]), np.array([f[2] for f in first.frames]))


@pytest.mark.parametrize("direction", ["give", "take"])
def test_the_panda_hands_over_in_each_direction(direction):
    """The same scene on the Franka Panda: its own camera mount, ready yaw and joints, judged by physics."""
    sc = HandoverScene.create("panda", width=160, height=120)
    try:
        assert sc.world.spec.name == "panda" and sc.q_start.shape == (sc.robot.n_joints,)
        assert np.allclose(sc.camera.T_world_camera[:3, 3], sc.world.spec.camera_eye, atol=1e-6)
        motion = motions(HandoverConfig(seed=5, robot="panda"), direction, 1, unseen=True)[0]
        log = sc.run(direction, motion, TeacherController(motion), locate_glove)
        assert log.success, log.reason
        assert log.min_human_distance_m > 0.0 and len(log.frames[0][2]) == sc.robot.n_joints
    finally:
        sc.close()


@pytest.mark.parametrize("kwargs", [{"n_demos": 2}, {"n_trials": 0}, {"directions": ("juggle",)}, {"frame_hz": 5.0},
                                    {"baseline_motions": 0},
                                    {"robot": "ur5"}])
def test_bad_config_raises(kwargs):
    with pytest.raises(InvalidParameterError):
        HandoverConfig(**kwargs)


def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys):
    assert main(["handover", "--out", str(tmp_path / "o"), "--demos", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "n_demos" in err[0]
    with pytest.raises(SystemExit) as exc:  # argparse refuses a robot without a spec
        main(["handover", "--out", str(tmp_path / "o"), "--robot", "ur5"])
    assert exc.value.code == 2 and "--robot" in capsys.readouterr().err


def test_errors_are_kinesym_errors():
    assert issubclass(ObjectNotFound, KinesymError)
