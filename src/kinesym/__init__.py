"""kinesym: kinesthetic demonstrations to robot skills a planner can sequence.

Stages (one subpackage each): ``perception`` (RGB-D frame -> object observation),
``grasp`` (contour -> two-finger grasp), ``promp`` (demonstrations -> Interaction ProMP),
``sim`` (PyBullet worlds), ``skills`` (taught skills), ``symbols`` (option data -> symbolic
model), ``planning`` (symbolic model -> plan), ``domains`` (toy option simulators behind the
``options`` protocol), ``collab`` (the collaborative tabletop), ``pipeline`` (the jobs),
``cli``. The layers they form are in ``docs/ARCHITECTURE.md`` and checked by ``lint-imports``.
"""

__version__ = "0.1.0"

from kinesym.errors import KinesymError

__all__ = ["KinesymError", "__version__"]
