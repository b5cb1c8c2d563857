"""The tabletop's skill cache: teaching the skill library once, deterministically, into a directory.

Parallel collection workers must not teach the skills each on their own (slow, and any
difference would make the data depend on the number of workers), so the library is
taught once from ``seed`` into a directory, written as a unit
(:func:`kinesym.io.atomic_directory`), and every worker loads it. Two processes teaching
the same directory at once both produce the same files; the later rename wins.

The cache (:func:`default_cache`: ``$KINESYM_CACHE`` or ``~/.cache/kinesym``) keys each
library by a digest of the skill and scene code (:func:`skills_code_digest`), the seed and
the number of demonstrations (:func:`cached_skills`). Teaching happens only when one of
these functions is asked to, never as a side effect of reading a configuration.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from kinesym.robots import DEFAULT_ROBOT

#: Demonstrations per skill (the teacher's kinesthetic demos).
N_DEMOS = 8


def default_cache() -> Path:
    """Directory for taught skills: ``$KINESYM_CACHE`` or ``~/.cache/kinesym``."""
    return Path(os.environ.get("KINESYM_CACHE") or Path.home() / ".cache" / "kinesym")


def skills_code_digest() -> str:
    """A short digest of the skill and scene code: a cached library is reused only if it matches."""
    import kinesym.collab.partner as policy_module
    import kinesym.sim.collab_partner as partner_module
    import kinesym.sim.collab_scene as scene_module
    import kinesym.sim.human as human_module
    import kinesym.sim.partner_motion as motion_module
    import kinesym.sim.touch as touch_module
    import kinesym.skills as skills_package

    h = hashlib.sha256()
    files = sorted(Path(skills_package.__file__).parent.glob("*.py")) + [
        Path(m.__file__) for m in (scene_module, partner_module, motion_module, human_module, policy_module,
                                   touch_module)]
    for f in files:
        h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:12]


def cached_skills_path(seed: int = 0, n_demos: int = N_DEMOS, *, robot: str = DEFAULT_ROBOT) -> Path:
    """Where the cache keeps the library taught on ``robot`` from ``seed`` with ``n_demos`` (it may not exist yet)."""
    return default_cache() / f"tabletop-skills-{robot}-{skills_code_digest()}-seed{int(seed)}-n{int(n_demos)}"


def cached_skills(seed: int = 0, n_demos: int = N_DEMOS, *, robot: str = DEFAULT_ROBOT) -> Path:
    """The cached library of ``robot``, ``seed`` and ``n_demos``, taught into the cache first if it is missing."""
    path = cached_skills_path(seed, n_demos, robot=robot)
    if not (path / "skills.json").is_file():
        teach_skills(path, robot=robot, seed=seed, n_demos=n_demos)
    return path


def teach_skills(path: str | os.PathLike[str], *, robot: str, seed: int = 0, n_demos: int = N_DEMOS,
                 on_progress=None) -> Path:
    """Teach pick, place, give and take in a fresh scene and save the library to ``path``.

    Parameters
    ----------
    path : path-like
        Library directory (``skills.json`` plus one npz per skill).
    robot : str
        The robot taught (a key of :data:`kinesym.robots.ROBOT_SPECS`); the library runs only on it.
    seed : int
        Seeds the demonstrations' layouts and motions.
    n_demos : int
        Demonstrations per skill.
    on_progress : callable(skill, kept, wanted), optional
        Passed to :meth:`SkillLibrary.teach`.
    """
    from kinesym.collab.partner import PartnerPolicy
    from kinesym.collab.tasks import SORT_TARGETS
    from kinesym.io import atomic_directory
    from kinesym.sim.collab_scene import CollabScene
    from kinesym.skills import SkillLibrary

    target = Path(path)
    with CollabScene(robot=robot) as scene:
        # a helpful partner takes what the robot holds out (the give demonstrations need one)
        scene.partner.policy = PartnerPolicy("helpful", dict(SORT_TARGETS))
        lib = SkillLibrary().teach(scene, n_demos=n_demos, seed=seed, on_progress=on_progress)
        with atomic_directory(target) as tmp:
            lib.save(tmp)
    return target
