"""kinesym: kinesthetic demonstrations to robot skills a planner can sequence.

Stages (one subpackage each): ``perception`` (RGB-D frame -> object observation),
``grasp`` (contour -> two-finger grasp), ``promp`` (demonstrations -> Interaction ProMP),
``sim`` (PyBullet Baxter world), ``symbols`` (option data -> symbolic model),
``planning`` (symbolic model -> plan), ``domains`` (option-level simulators).
"""

__version__ = "0.1.0"

from kinesym.errors import KinesymError

__all__ = ["KinesymError", "__version__"]
