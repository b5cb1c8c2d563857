"""Teaching the tabletop's skill library once, deterministically, into a directory.

Parallel collection workers must not teach the skills each on their own (slow, and any
difference would make the data depend on the number of workers), so the library is
taught once from ``seed`` into a directory, written as a unit
(:func:`kinesym.io.atomic_directory`), and every worker loads it. Two processes teaching
the same directory at once both produce the same files; the later rename wins.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Demonstrations per skill (the teacher's kinesthetic demos).
N_DEMOS = 8


def teach_skills(path: str | os.PathLike[str], *, seed: int = 0, n_demos: int = N_DEMOS,
                 on_progress=None) -> Path:
    """Teach pick, place, give and take in a fresh scene and save the library to ``path``.

    Parameters
    ----------
    path : path-like
        Library directory (``skills.json`` plus one npz per skill).
    seed : int
        Seeds the demonstrations' layouts and motions.
    n_demos : int
        Demonstrations per skill.
    on_progress : callable(skill, kept, wanted), optional
        Passed to :meth:`SkillLibrary.teach`.
    """
    from kinesym.io import atomic_directory
    from kinesym.sim.collab_scene import CollabScene
    from kinesym.skills import SkillLibrary

    target = Path(path)
    with CollabScene() as scene:
        lib = SkillLibrary().teach(scene, n_demos=n_demos, seed=seed, on_progress=on_progress)
        with atomic_directory(target) as tmp:
            lib.save(tmp)
    return target
