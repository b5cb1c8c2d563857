"""A third-person view of the scene for people: the robot, the table and the partner's whole body.

The chest camera is the robot's sensor (small frames, the table from above). For a report a
person wants to see both agents: :func:`third_person_camera` is a pinhole camera beside the
table (on the robot's right, looking across), framing Baxter's arm, the table and the standing
partner head to foot. It renders with the same TinyRenderer as the chest camera and is never
an input of a robot decision; scenes render it only when a video is recorded, at
:data:`VIEW_HZ`, so it costs nothing otherwise.
"""

from __future__ import annotations

from kinesym.errors import InvalidParameterError
from kinesym.sim.camera import ChestCamera

#: Smallest frame a person can watch comfortably, and the default size (pixels).
MIN_SIZE = (480, 360)
#: Eye and look-at point (world frame, m) and horizontal field of view (deg).
VIEW_EYE = (0.60, -2.55, 0.80)
VIEW_TARGET = (0.62, -0.20, -0.12)
VIEW_HFOV_DEG = 62.0
#: Frames per simulated second of a recorded view.
VIEW_HZ = 5.0
#: ... and of a long collaborative episode (a minute or more of simulated time).
LONG_VIEW_HZ = 2.0


def third_person_camera(width: int = MIN_SIZE[0], height: int = MIN_SIZE[1]) -> ChestCamera:
    """The side view (module docstring) at ``width`` x ``height`` >= :data:`MIN_SIZE` pixels.

    Raises
    ------
    InvalidParameterError
        A frame smaller than :data:`MIN_SIZE`.
    """
    if width < MIN_SIZE[0] or height < MIN_SIZE[1]:
        raise InvalidParameterError(f"the third-person view needs at least {MIN_SIZE[0]}x{MIN_SIZE[1]} pixels, "
                                    f"got {width}x{height}")
    return ChestCamera(width, height, eye=VIEW_EYE, target=VIEW_TARGET, hfov_deg=VIEW_HFOV_DEG)
