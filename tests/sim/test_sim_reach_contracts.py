"""Review hardening: unreachable or malformed placements raise UnreachableTarget / clear errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.pipeline import DemoConfig, execute_reach, run_demo
from kinesym.sim.camera import ChestCamera
from kinesym.sim.teacher import Teacher, check_reachable
from kinesym.sim.world import ObjectSpec, Placement


def test_off_table_placements_are_unreachable_and_invalid():
    for xy in ((2.0, 0.0), (0.6, -3.0)):
        with pytest.raises(UnreachableTarget, match="not on the table"):
            Placement(*xy)
        with pytest.raises(InvalidParameterError):
            Placement(*xy)


@pytest.mark.parametrize("kwargs", [{"x": float("nan"), "y": -0.3}, {"x": 0.6, "y": -0.3, "yaw": float("inf")},
                                    {"x": "0.6", "y": None}])
def test_non_finite_or_non_numeric_placements_are_rejected(kwargs):
    with pytest.raises(InvalidParameterError, match="Placement"):
        Placement(**kwargs)


def test_check_reachable_accepts_the_demo_region_and_rejects_the_far_corner(clean_world):
    spec = ObjectSpec()
    check_reachable(clean_world.robot, spec, Placement(0.64, -0.29, 0.3, "horizontal"))  # no error
    with pytest.raises(UnreachableTarget, match="out of the arm's reach"):
        check_reachable(clean_world.robot, spec, Placement(1.05, -0.3))


def test_teacher_raises_unreachable_even_where_the_camera_cannot_see(clean_world):
    seen = []
    teacher = Teacher(clean_world, ChestCamera.for_robot("baxter", 160, 120), lambda frame: seen.append(frame) or np.zeros(9))
    with pytest.raises(UnreachableTarget):
        teacher.demonstrate_grasp(ObjectSpec(), Placement(1.05, 0.40), verify=False)  # far left: out of view too
    assert not seen  # refused before perceiving


def test_run_demo_refuses_a_file_as_output_directory(tmp_path):
    target = tmp_path / "report"
    target.write_text("not a directory")
    with pytest.raises(InvalidParameterError, match="output directory"):
        run_demo(DemoConfig(n_demos=3, n_trials=1, width=160, height=120), target)


def test_cli_demo_bad_input_is_one_stderr_line_without_pybullet_banner():
    res = subprocess.run([sys.executable, "-m", "kinesym", "demo", "--demos", "2"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == ["kinesym demo: error: n_demos must be >= 3 to fit a ProMP, got 2"]


def test_malformed_sim_arguments_raise_kinesym_errors(clean_world):
    robot = clean_world.robot
    for quat in ((0.0, 0.0, 1.0), "abc", (np.nan, 0.0, 0.0, 1.0)):
        with pytest.raises(InvalidParameterError, match="orientation"):
            robot.ik(np.array([0.6, -0.3, 0.0]), quat)
    for size in ("ab", 5, (0.02, "x")):
        with pytest.raises(InvalidParameterError, match="size"):
            ObjectSpec(size=size)
    assert ObjectSpec(size=[0.02, 0.1]).size == (0.02, 0.1)
    with pytest.raises(InvalidParameterError, match="position"):
        clean_world.add_marker(np.zeros(2))
    with pytest.raises(InvalidParameterError, match="ObjectSpec"):
        clean_world.add_object("box", Placement(0.6, -0.3))
    with pytest.raises(InvalidParameterError, match="seconds"):
        clean_world.settle(float("nan"))
    with pytest.raises(InvalidParameterError, match="q must"):
        execute_reach(clean_world, np.zeros((10, 6)), np.linspace(0.0, 1.0, 10))
    for bad in ({"n_demos": 3.5}, {"spec": "box"}, {"x_range": (0.9, 0.5)}, {"seed": -1}):
        with pytest.raises(InvalidParameterError):
            DemoConfig(**bad)


def test_negative_seeds_are_rejected_before_numpy_sees_them(clean_world):
    with pytest.raises(InvalidParameterError, match="seed"):
        ChestCamera.for_robot("baxter", 160, 120, seed=-1)
    with pytest.raises(InvalidParameterError, match="seed"):
        Teacher(clean_world, ChestCamera.for_robot("baxter", 160, 120), lambda frame: np.zeros(9), seed=-3)


def test_a_closed_world_says_so():
    from kinesym.errors import SimulationError
    from kinesym.sim.world import World

    world = World("baxter")
    world.close()
    with pytest.raises(SimulationError, match="closed"):
        world.step()
