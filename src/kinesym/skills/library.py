"""The skill library: teach from scripted kinesthetic demonstrations, save, load, run.

Teaching one skill: for demonstration *i* the skill builds a scene (its own layout from
``seed``; for place and give the teacher first picks an object up), perceives the context
on the chest camera, and the teacher (:meth:`SkillKind.script`, IK allowed) moves the arm
and the gripper while the measured joints and the gripper command are recorded. A
demonstration whose outcome the skill's own physics judge rejects is discarded (the person
teaching would redo it). A :class:`~kinesym.promp.ProMP` is fitted to the kept ones over
``[context, joints, gripper]`` (the scene's robot's joints, channels ``q1 .. qJ``).

Files: ``DIR/skills.json`` (kind ``"skill-library"``: names, context names, demo counts,
seed, the robot taught on) and one versioned ``DIR/<name>.npz`` per skill (the ProMP file). ``DIR`` is written as
a unit (:func:`kinesym.io.atomic_directory`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym import io as kio
from kinesym.blas import single_threaded_blas, small_blas
from kinesym.errors import DemonstrationError, InvalidParameterError, KinesymError, ModelFileError
from kinesym.promp import ProMP, ProMPMixture, load_motion_model
from kinesym.safe_open import read_bytes
from kinesym.skills.kinds import KINDS, NotStarted
from kinesym.skills.motion import script_to_joints, track
from kinesym.skills.skill import Skill, SkillOutcome
from kinesym.skills.teaching import demo_layout, put_in_gripper
from kinesym.validate import LIMITS

LIBRARY_KIND = "skill-library"
LIBRARY_VERSION = 2  # 2: a label in each skill file and its SHA-256 in skills.json
SKILL_NAMES = ("pick", "place", "give", "take")
#: Basis functions per DOF: the motions have 4–5 parts (reach, grip, lift, home) in ~5 s.
N_BASIS = 20
Progress = Callable[[str, int, int], None]
#: Most demonstrations one skill may ask for (each is a few seconds of physics).
MAX_DEMOS = LIMITS.max_demos
#: Demonstrations per skill: pick and take need ~1 cm at the grasp (12 demos: max 6 mm off on
#: new layouts, 8 demos: up to 2 cm); give spans a 3-D box of handover points (its 8 corners +
#: centre); place has an 8-D context (spot, φ, r, hand start) over two trays 54 cm apart —
#: with 6 demonstrations one teaching seed put 5 of 9 objects outside the tray.
DEFAULT_DEMOS = {"pick": 12, "place": 10, "give": 10, "take": 12}


class SkillLibrary:
    """Named :class:`Skill` objects.

    Parameters
    ----------
    skills : mapping of str to Skill, optional
    meta : dict, optional
        Teaching record (seed, demos kept/attempted per skill, ``robot``: the name of the robot spec
        the skills were taught on; a library runs only on that robot).
    """

    def __init__(self, skills: dict[str, Skill] | None = None, meta: dict[str, Any] | None = None) -> None:
        self._skills: dict[str, Skill] = dict(skills or {})
        self.meta: dict[str, Any] = dict(meta or {})

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._skills)

    def __getitem__(self, name: str) -> Skill:
        if name not in self._skills:
            raise InvalidParameterError(f"unknown skill {name!r} (this library has {list(self._skills)})")
        return self._skills[name]

    def __contains__(self, name: object) -> bool:
        return name in self._skills

    def __len__(self) -> int:
        return len(self._skills)

    def __repr__(self) -> str:
        return f"SkillLibrary({list(self._skills)})"

    @property
    def robot(self) -> str | None:
        """Name of the robot spec the skills were taught on (``None`` for a library without that record)."""
        robot = self.meta.get("robot")
        return robot if isinstance(robot, str) else None

    def check_robot(self, scene) -> None:
        """Raise :class:`InvalidParameterError` unless ``scene``'s robot is the one the skills were taught on."""
        name = scene.world.spec.name
        if self.robot is not None and self.robot != name:
            raise InvalidParameterError(f"these skills were taught on the {self.robot!r} robot, the scene has {name!r}")

    def run(self, name: str, world, **args: Any) -> SkillOutcome:
        """Execute skill ``name`` in ``world`` (a :class:`~kinesym.sim.collab_scene.CollabScene`) with its robot.

        Raises
        ------
        InvalidParameterError
            Unknown skill or argument, or a scene whose robot is not the one the skills were taught on.
        """
        self.check_robot(world)
        return self[name].execute(world, **args)

    # --- teaching ------------------------------------------------------------------------

    def teach(self, world, *, n_demos: int | dict[str, int] | None = None, seed: int = 0,
              skills: Sequence[str] = SKILL_NAMES, n_basis: int = N_BASIS, motion: str = "promp",
              on_progress: Progress | None = None) -> SkillLibrary:
        """Demonstrate and fit each of ``skills`` in ``world`` (a CollabScene); returns ``self``.

        Parameters
        ----------
        world : CollabScene
            Its layout is replaced by the demonstrations' layouts.
        n_demos : int or dict, optional
            Kept demonstrations per skill (or per skill name; default :data:`DEFAULT_DEMOS`);
            at most 3× as many attempts.
        seed : int
            Seeds every layout and the teacher's variation.
        skills : sequence of str
        n_basis : int
            Basis functions per DOF of each ProMP.
        motion : str
            ``"promp"`` (one ProMP per skill) or ``"mixture"`` (a
            :class:`~kinesym.promp.ProMPMixture` with ``n_components="auto"``, chosen by
            held-out likelihood of the joints given the context; executed by its most probable
            component's posterior).
        on_progress : callable, optional
            ``on_progress(skill_name, kept, wanted)`` after each attempt.

        Raises
        ------
        DemonstrationError
            If fewer than 3 demonstrations of a skill succeeded.
        """
        if not (isinstance(seed, int | np.integer) and seed >= 0):
            raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
        if motion not in ("promp", "mixture"):
            raise InvalidParameterError(f"motion must be 'promp' or 'mixture', got {motion!r}")
        if n_demos is not None and not isinstance(n_demos, int | np.integer | dict):
            raise InvalidParameterError(f"n_demos must be an integer or a dict of skill -> integer, "
                                        f"got {type(n_demos).__name__} {n_demos!r}"[:200])
        for name in skills:
            if name not in KINDS:
                raise InvalidParameterError(f"unknown skill {name!r} (skills: {sorted(KINDS)})")
            want = (n_demos or DEFAULT_DEMOS).get(name, DEFAULT_DEMOS[name]) if not isinstance(n_demos, int) else n_demos
            if not (isinstance(want, int | np.integer) and not isinstance(want, bool) and 3 <= want <= MAX_DEMOS):
                raise InvalidParameterError(f"n_demos must be an integer in 3..{MAX_DEMOS}, got {want!r}"[:200])
            self.check_robot(world)
            spec = world.world.spec
            demos, attempts = self._demonstrate(world, name, int(want), seed, on_progress)
            with single_threaded_blas():
                model = _fit_model(motion, name, demos, n_basis, seed, spec.joint_names)
            self._skills[name] = Skill(name, model)
            self.meta.setdefault("skills", {})[name] = {"n_demos": len(demos), "attempts": attempts}
        self.meta["seed"] = int(seed)
        self.meta["robot"] = world.world.spec.name
        world.reset(world.layout)
        return self

    def _demonstrate(self, scene, name: str, want: int, seed: int,
                     on_progress: Progress | None) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
        kind = KINDS[name]
        base = 1000 * (SKILL_NAMES.index(name) + 1) + 97 * seed
        demos: list[tuple[np.ndarray, np.ndarray]] = []
        failures: list[str] = []
        attempt = 0
        while len(demos) < want and attempt < 3 * want:
            rng = np.random.default_rng([seed, SKILL_NAMES.index(name), attempt])
            try:
                args = kind.setup_demo(scene, base + attempt, attempt, lambda s, hand: _teacher_pick(scene, s, hand))
                target = kind.target(scene, scene.render(), kind.check_args(args))
                demo = _teacher_run(scene, kind, target, rng)
                if demo is not None:
                    demos.append(demo)
                else:
                    failures.append("judge rejected")
            except KinesymError as exc:
                if isinstance(exc, InvalidParameterError) and not isinstance(exc, NotStarted):
                    raise
                failures.append(f"{type(exc).__name__}: {exc}")
            attempt += 1
            if on_progress is not None:
                on_progress(name, len(demos), want)
        if len(demos) < 3:
            raise DemonstrationError(f"only {len(demos)} {name} demonstrations of {attempt} succeeded "
                                     f"(last failures: {failures[-3:]})")
        return demos, attempt

    # --- files ---------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``skills.json`` and one ``<name>.npz`` per skill into directory ``path`` atomically.

        Each skill file's header carries a label (skill name, model class, DOF names, context
        names) and ``skills.json`` the SHA-256 of each file, both checked by :meth:`load`.
        """
        if not self._skills:
            raise InvalidParameterError("cannot save an empty skill library")
        target = Path(path)
        entries = []
        with kio.atomic_directory(target) as tmp:
            tmp = Path(tmp)
            for s in self._skills.values():
                file = tmp / f"{s.name}.npz"
                s.model.save(file)
                kio.set_label(file, _label(s.name, s.model, s.context_names))
                entries.append({"name": s.name, "file": file.name, "context_names": list(s.context_names),
                                "model": type(s.model).__name__, "sha256": _digest(file)})
            kio.save_json(tmp / "skills.json", LIBRARY_KIND, {"skills": entries, "meta": self.meta},
                          version=LIBRARY_VERSION)
        return target

    @classmethod
    @small_blas  # the model files' validation decomposes (c + J + 1)K-square covariances
    def load(cls, path: str | os.PathLike[str]) -> SkillLibrary:
        """Read a directory written by :meth:`save`.

        Every entry of ``skills.json`` must name a known skill once and its own file once; the
        file's SHA-256 must match the entry's, and its label (skill, model class, DOF names,
        context names) must match the entry and the skill kind. So swapped files, two entries
        sharing a file, a foreign model file or a ``"model"`` field that lies are refused.

        Raises
        ------
        ModelFileError
            Missing, foreign, truncated or inconsistent files (naming the file and field).
        """
        root = Path(path)
        index = root / "skills.json"
        doc = kio.load_json(index, LIBRARY_KIND, versions=(LIBRARY_VERSION,))
        entries, meta = doc.get("skills"), doc.get("meta")
        if not isinstance(entries, list) or not entries:
            raise ModelFileError(f"{index}: field 'skills': must be a non-empty list of skill entries")
        if len(entries) > len(KINDS):
            raise ModelFileError(f"{index}: field 'skills': {len(entries)} entries, but there are {len(KINDS)} skills")
        if meta is not None and not isinstance(meta, dict):
            raise ModelFileError(f"{index}: field 'meta': must be a JSON object, got {type(meta).__name__}")
        skills: dict[str, Skill] = {}
        files: set[str] = set()
        for i, e in enumerate(entries):
            name, file = _check_entry(index, i, e, skills, files)
            skills[name] = _load_skill(root / file, e)
        return cls(skills, meta=meta or {})


def _check_entry(index: Path, i: int, e: Any, seen: dict, files: set[str]) -> tuple[str, str]:
    """The skill name and file name of entry ``i`` of ``skills.json`` (refused unless well-formed)."""
    where = f"{index}: field 'skills[{i}]"
    if not isinstance(e, dict):
        raise ModelFileError(f"{where}': must be a JSON object, got {type(e).__name__}")
    for key, typ in (("name", str), ("file", str), ("model", str), ("sha256", str), ("context_names", list)):
        if not isinstance(e.get(key), typ):
            raise ModelFileError(f"{where}.{key}': must be a {typ.__name__}, got {type(e.get(key)).__name__}")
    name, file = e["name"], e["file"]
    if name not in KINDS:
        raise ModelFileError(f"{where}.name': unknown skill {name[:40]!r} (skills: {sorted(KINDS)})")
    if name in seen:
        raise ModelFileError(f"{where}.name': skill {name!r} is listed twice")
    if file != f"{name}.npz":
        raise ModelFileError(f"{where}.file': skill {name!r} must be in {name}.npz, not {file[:60]!r}")
    if file in files:
        raise ModelFileError(f"{where}.file': {file!r} is listed twice")
    files.add(file)
    if e["model"] not in MODEL_CLASSES:
        raise ModelFileError(f"{where}.model': must be one of {sorted(MODEL_CLASSES)}, got {e['model'][:40]!r}")
    return name, file


def _load_skill(file: Path, e: dict) -> Skill:
    """Load and check one skill file against its ``skills.json`` entry (see :meth:`SkillLibrary.load`)."""
    name = e["name"]
    if _digest(file) != e["sha256"]:
        raise ModelFileError(f"{file}: field 'sha256': the file's digest differs from skills.json's; "
                             "it was replaced or swapped with another skill's file")
    label = kio.file_label(file)
    if label is None:
        raise ModelFileError(f"{file}: field 'label': missing; not a skill file of this library")
    model = load_motion_model(file)  # a ProMP or a mixture file
    expected = _label(name, model, KINDS[name].context_names)
    n_joints = len(model.dim_names_) - len(KINDS[name].context_names) - 1  # the taught robot's joint count
    dims = [*KINDS[name].context_names, *(f"q{i}" for i in range(1, n_joints + 1)), "gripper"]
    if n_joints < 1 or list(model.dim_names_) != dims:
        raise ModelFileError(f"{file}: field 'dim_names': is {list(model.dim_names_)[:12]} but skill {name!r} "
                             f"moves {dims}")
    for key in ("skill", "model", "dim_names", "context_names"):
        if label.get(key) != expected[key]:
            raise ModelFileError(f"{file}: field 'label.{key}': is {str(label.get(key))[:80]} but skill {name!r} "
                                 f"needs {str(expected[key])[:80]}")
    if e["model"] != expected["model"]:
        raise ModelFileError(f"{file}: field 'model': skills.json says {e['model']!r} but the file holds a "
                             f"{expected['model']!r}")
    if list(e["context_names"]) != list(expected["context_names"]):
        raise ModelFileError(f"{file}: field 'context_names': skills.json says {e['context_names']} but skill "
                             f"{name!r} has {expected['context_names']}")
    try:
        return Skill(name, model)
    except InvalidParameterError as exc:
        raise ModelFileError(f"{file}: {exc}") from None


#: Model classes a skill file may hold (``skills.json``'s ``model`` field).
MODEL_CLASSES = ("ProMP", "ProMPMixture")


def _label(name: str, model: Any, context_names: Sequence[str]) -> dict[str, Any]:
    """What a skill file says it is: its skill, model class, DOF names and context layout."""
    return {"skill": name, "model": type(model).__name__, "dim_names": list(model.dim_names_),
            "context_names": list(context_names)}


def _digest(file: Path) -> str:
    """SHA-256 of a skill file (read through the bounded reader)."""
    import hashlib

    return hashlib.sha256(read_bytes(file, limit=MAX_SKILL_FILE_BYTES, what="skill file")).hexdigest()


#: Largest skill file read (bytes): a (c + 8)-DOF ProMP of 20 basis functions is ~1 MB.
MAX_SKILL_FILE_BYTES = 256 << 20


def _fit_model(motion: str, name: str, demos: list[tuple[np.ndarray, np.ndarray]], n_basis: int, seed: int,
               joint_names: Sequence[str]):
    """A ProMP (or mixture) over ``[context, joints, gripper]`` fitted to ``(y, t)`` demonstrations."""
    names = (*KINDS[name].context_names, *joint_names, "gripper")
    arrays, times = [d[0] for d in demos], [d[1] for d in demos]
    if motion == "mixture":
        c = len(KINDS[name].context_names)
        return ProMPMixture("auto", n_basis=n_basis, context_dims=range(c), seed=seed, dim_names=names).fit(
            arrays, times=times)
    return ProMP(n_basis, dim_names=names).fit(arrays, times=times)


def _teacher_run(scene, kind, target, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray] | None:
    """Run the teacher's script for ``target``; the recorded ``(y (T, c + J + 1), t (T,))`` or None if judged failed."""
    robot = scene.world.robot
    speed = float(rng.uniform(0.9, 1.1))
    segments = kind.script(scene, target, speed, rng)
    grip0 = robot.finger_limit_m if kind.start_open else 0.0
    t, q, grip = script_to_joints(robot, robot.joint_positions(), grip0, segments)
    with scene.judging():
        target = kind.judge_start(scene, target)
    tracked = track(scene, t, q, grip, gate=kind.gate(scene, target), max_wait_s=kind.max_wait_s)
    with scene.judging():
        reason = kind.judge(scene, target, tracked.aborted)
    kind.finish(scene, target, reason)
    if reason:
        return None
    y = np.hstack([np.broadcast_to(target.context, (tracked.t.size, target.context.size)), tracked.joints,
                   tracked.grip[:, None]])
    return y, tracked.t


def _teacher_pick(scene, seed: int, hand: np.ndarray | None) -> None:
    """The teacher hands an object to the robot (not recorded) so a place or a give can be
    demonstrated; the layout puts the partner's hand at ``hand``.

    The arm starts within ±3 cm of the robot's ready pose (the hand-start context varies); the grasp
    height is drawn like what pick produces (5.5–7.5 cm above the object's base).
    """
    rng = np.random.default_rng([seed, 99])
    layout, color = demo_layout(seed, seed, hand=hand)
    scene.reset(layout)
    start = np.asarray(scene.world.ready_position) + rng.uniform(-0.03, 0.03, size=3)
    put_in_gripper(scene, color, grasp_height_m=float(rng.uniform(0.055, 0.075)), start=start)
