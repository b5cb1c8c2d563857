"""Object models from files: ``.ply`` (mesh or point cloud) and ``.pcd`` point clouds (Open3D).

A mesh is sampled uniformly on its surface (``n_samples`` points), as correspondence
grouping needs surface points, not the handful of vertices a box mesh has.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.perception.model import open3d
from kinesym.quiet import quiet_fd
from kinesym.safe_open import MAX_IMAGE_BYTES, check_regular

MODEL_SUFFIXES = (".ply", ".pcd")


def read_model_points(path: str | os.PathLike[str], *, n_samples: int = 5000, seed: int = 0) -> np.ndarray:
    """Surface points (M, 3) of the model in ``path``, in the file's units (metres expected).

    Raises
    ------
    InvalidParameterError
        Missing file, another suffix, or no readable points (Open3D reads nothing).
    """
    path = Path(path)
    if path.suffix.lower() not in MODEL_SUFFIXES:
        raise InvalidParameterError(f"model {str(path)!r}: expected a .ply or .pcd file")
    check_regular(path, limit=MAX_IMAGE_BYTES, what="model file", error=InvalidParameterError)
    o3d = open3d()
    # RPly writes its own complaints about a garbage file straight to fd 2: we report it in one line
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error), quiet_fd("stderr"):
        if path.suffix.lower() == ".ply":
            mesh = o3d.io.read_triangle_mesh(str(path))
            if mesh.has_triangles():
                o3d.utility.random.seed(int(seed))
                return np.asarray(mesh.sample_points_uniformly(number_of_points=n_samples).points)
        points = np.asarray(o3d.io.read_point_cloud(str(path)).points)
    if points.shape[0] == 0:
        raise InvalidParameterError(f"model {str(path)!r}: no points could be read (empty or not a {path.suffix} file)")
    return points
