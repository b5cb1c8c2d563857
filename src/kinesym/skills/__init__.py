"""kinesym.skills — ProMP skills the robot learned kinesthetically, run as options in physics.

* :class:`Skill` (``skill.py``) — name, motion model (a ProMP over ``[context, the robot's joints,
  gripper]``), ``context_dims``, ``context(scene)``, ``execute(scene, **args) -> SkillOutcome``.
* :class:`SkillLibrary` (``library.py``) — ``teach(scene, n_demos=..., seed=...)``, ``save(dir)``,
  ``SkillLibrary.load(dir)``, ``lib[name]``, ``lib.names``, ``lib.run(name, scene, **args)``.
* ``kinds.py`` — what pick, place, give and take perceive, demonstrate and judge.
* ``motion.py`` — the teacher's Cartesian scripts and the joint + gripper tracking.
* ``percepts.py`` — objects, the partner's glove and free spots from chest-camera frames.

Typical use::

    from kinesym.sim.collab_scene import CollabScene, Layout
    from kinesym.skills import SkillLibrary

    with CollabScene(Layout.random(3), robot="baxter") as scene:   # or "panda"
        lib = SkillLibrary().teach(scene, n_demos=8, seed=0)
        scene.reset(Layout.random(4))
        out = lib.run("pick", scene, color="blue")      # SkillOutcome(success, reason, duration_s)
        out = lib.run("place", scene, region="left_tray")
"""

from kinesym.skills.kinds import KINDS, NotStarted, Target
from kinesym.skills.library import SKILL_NAMES, SkillLibrary
from kinesym.skills.skill import Skill, SkillOutcome

__all__ = ["KINDS", "SKILL_NAMES", "NotStarted", "Skill", "SkillLibrary", "SkillOutcome", "Target"]
