"""Loading a :class:`~kinesym.robots.RobotSpec`'s URDF: where the files of each source live.

The specs themselves are pure data in :mod:`kinesym.robots` (re-exported here); this module
adds what needs the installed packages: the ``example-robot-data`` wheel's share directory
and the ``pybullet_data`` root, and the path of a spec's URDF with the directory its meshes
resolve against. :class:`~kinesym.sim.robot.Robot` loads it.
"""

from __future__ import annotations

import site
from pathlib import Path

from kinesym.errors import SimulationError
from kinesym.robots import (  # noqa: F401  (re-exported: the specs by their old home)
    BAXTER,
    DEFAULT_ROBOT,
    PANDA,
    ROBOT_SPECS,
    URDF_SOURCES,
    RobotSpec,
    get_robot_spec,
)


def example_robot_data_share() -> Path:
    """The ``cmeel.prefix/share`` directory of the installed ``example-robot-data`` wheel.

    URDFs inside refer to meshes as ``package://example-robot-data/...``; PyBullet resolves them
    once this directory is on its search path.

    Raises
    ------
    SimulationError
        If the wheel is not installed.
    """
    roots = [Path(s) for s in site.getsitepackages()] + [Path(site.getusersitepackages())]
    for root in roots:
        share = root / "cmeel.prefix" / "share"
        if (share / "example-robot-data" / "robots").is_dir():
            return share
    raise SimulationError("example-robot-data not found: install the 'example-robot-data' package")


def _pybullet_data_root() -> Path:
    try:
        import pybullet_data
    except ImportError:  # pragma: no cover - pybullet ships it
        raise SimulationError("pybullet_data not found: install 'pybullet'") from None
    return Path(pybullet_data.getDataPath())


def urdf_path(spec: RobotSpec | str) -> tuple[Path, Path]:
    """Paths of ``spec``'s URDF and of the directory its meshes resolve against.

    Raises
    ------
    SimulationError
        If the source package or the file is missing.
    """
    spec = get_robot_spec(spec)
    root = example_robot_data_share() if spec.urdf_source == "example-robot-data" else _pybullet_data_root()
    urdf = root / spec.urdf_relpath
    if not urdf.is_file():
        raise SimulationError(f"{spec.name}: URDF {urdf} not found (package {spec.urdf_source!r})")
    return urdf, root
