"""kinesym.perception: RGB-D frame → :class:`~kinesym.types.ObjectObservation` (paper §II-A).

* :func:`locate` — colour segmentation, 3D centroid at the pixel centroid, grasp contacts
  lifted to 3D, optional model pose by correspondence grouping.
* :func:`recognize` — 6-DoF pose of a known model in a scene cloud (FPFH + geometric
  consistency grouping + ICP, Open3D); :class:`ObjectModel` prepares a model once.
* :mod:`~kinesym.perception.camera` — pinhole maths and the OpenGL/PyBullet bridge
  (:func:`intrinsics_from_fov`, :func:`intrinsics_from_projection`,
  :func:`depth_from_opengl_buffer`, :func:`T_world_camera_from_view_matrix`).
* :mod:`~kinesym.perception.segment` — :class:`HSVRange`, the colour ``PRESETS``, :func:`segment`.
"""

from kinesym.perception.camera import (
    T_world_camera_from_view_matrix,
    backproject,
    depth_from_opengl_buffer,
    intrinsics,
    intrinsics_from_fov,
    intrinsics_from_projection,
    point_cloud,
    project,
    view_matrix_from_T_world_camera,
)
from kinesym.perception.locate import locate
from kinesym.perception.recognize import ObjectModel, Recognition, recognize, recognize_detailed
from kinesym.perception.segment import PRESETS, HSVRange, Segmentation, segment

__all__ = [
    "PRESETS",
    "HSVRange",
    "ObjectModel",
    "Recognition",
    "Segmentation",
    "T_world_camera_from_view_matrix",
    "backproject",
    "depth_from_opengl_buffer",
    "intrinsics",
    "intrinsics_from_fov",
    "intrinsics_from_projection",
    "locate",
    "point_cloud",
    "project",
    "recognize",
    "recognize_detailed",
    "segment",
    "view_matrix_from_T_world_camera",
]
