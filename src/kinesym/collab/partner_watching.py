"""The robot watching its partner at the collaborative table, and recognising each action early.

While an episode runs, :class:`GloveTrack` takes the chest camera's small frames
(:meth:`~kinesym.sim.collab_scene.CollabScene.watch_partner`, 15 Hz) and keeps what the robot
perceives in them: the glove's centroid and the objects' centroids (colour masks and depth,
:func:`~kinesym.collab.state.perceive_centroid`), and its own grasp point from its joints. No
ground truth enters the track.

After the episodes, each of the partner's actions (the judge's record: primitive, target, start
and end) cuts a :class:`~kinesym.sim.partner_watch.WatchedMotion` out of its episode's track:
the glove's frames from :data:`PRE_S` before the start to :data:`HOLD_S` after the end, with the
candidate targets as the robot knows them at the first frame — the objects it sees, the trays'
and pass spots' places (the table's layout) and, while it believes it carries an object, its own
grasp point (what the partner would take).

:func:`recognise_by_folds` learns a :class:`~kinesym.collab.recognition.PartnerRecognizer`
(one ProMP per primitive, Maeda et al., IJRR 2017) from the actions of every other fold of
episodes and runs it frame by frame on the held-out fold: every action is recognised by a model
that never saw its episode. The labels of the training actions are the judge's record, as a
person annotating demonstrations would give them; at run time the recogniser sees only frames.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from kinesym.collab.recognition import MIN_MOTIONS, PartnerRecognizer
from kinesym.collab.recognition_eval import FRACTIONS, answers_at_fractions
from kinesym.collab.state import GLOVE, perceive_centroid
from kinesym.errors import InvalidParameterError
from kinesym.sim.partner_primitives import NO_TARGET, TARGET_KIND, TableTargets
from kinesym.sim.partner_watch import WatchedMotion
from kinesym.types import RGBDFrame

#: The partner's primitives at the table as the recogniser names them (going back to rest is
#: a motion unrelated to the task, like idling).
RECOGNISED_AS = {"reach": "reach", "place": "place", "offer": "offer", "take": "take", "idle": "idle",
                 "rest": "idle"}
#: A watched action starts this long before the partner's primitive starts and ends this long
#: after it (s): the recogniser detects the onset itself.
PRE_S, HOLD_S = 0.2, 0.2
#: Folds of episodes for :func:`recognise_by_folds`.
N_FOLDS = 2


@dataclass
class GloveTrack:
    """What the robot saw of one episode, frame by frame (a ``watch_partner`` callback).

    Attributes
    ----------
    t : list of float
        Frame times (s, world clock).
    t0 : float
        The episode's start on the world clock (s).
    glove : list of ndarray (3,)
        Perceived glove centroid per frame (world, m); NaN where not seen.
    objects : list of dict
        Perceived object centroids per frame, by colour (world, m).
    grasp : list of ndarray (3,) or None
        The robot's grasp point (from its joints) while it believes it carries an object.
    """

    colors: tuple[str, ...]
    carrying: Callable[[], np.ndarray | None] | None = None
    #: The episode's start on the world clock (s): the partner's actions are timed from it.
    t0: float = 0.0
    t: list[float] = field(default_factory=list)
    glove: list[np.ndarray] = field(default_factory=list)
    objects: list[dict[str, np.ndarray]] = field(default_factory=list)
    grasp: list[np.ndarray | None] = field(default_factory=list)

    def __call__(self, t: float, frame: RGBDFrame) -> None:
        g = perceive_centroid(frame, GLOVE)
        self.t.append(float(t))
        self.glove.append(np.full(3, np.nan) if g is None else g)
        seen = {c: perceive_centroid(frame, c) for c in self.colors}
        self.objects.append({c: v for c, v in seen.items() if v is not None})
        self.grasp.append(None if self.carrying is None else self.carrying())


@dataclass(frozen=True)
class TableKnowledge:
    """Where the partner may put things, as the robot knows the table (world, m): tray centres and
    the spots a passed or taken-back object goes to, at an object's resting height."""

    places: dict[str, np.ndarray]


def watched_actions(track: GloveTrack, actions: Sequence[dict], table: TableKnowledge,
                    episode: int) -> list[tuple[int, WatchedMotion, dict]]:
    """The partner's finished actions (report rows: ``primitive``, ``target``, ``t_start``, ``t_end``
    in s from the episode's start) cut out of ``track`` as watched motions: ``(episode, motion, row)``."""
    times = np.asarray(track.t, float) - track.t0
    glove = np.asarray(track.glove, float).reshape(-1, 3)
    out = []
    for a in actions:
        if a["t_end"] is None or a["primitive"] not in RECOGNISED_AS:
            continue
        t0, t1 = float(a["t_start"]) - PRE_S, float(a["t_end"]) + HOLD_S
        idx = np.flatnonzero((times >= t0) & (times <= t1))
        if idx.size < 3:
            continue
        first = int(idx[0])
        primitive = RECOGNISED_AS[a["primitive"]]
        grasp = track.grasp[first]
        targets = TableTargets(objects=track.objects[first], trays=table.places,
                               handover={} if grasp is None else {"robot": grasp})
        target = a["target"] if TARGET_KIND[primitive] in ("object", "tray") else _no_target(primitive)
        rel = times[idx] - t0
        onset, arrival = PRE_S, PRE_S + float(a["t_end"]) - float(a["t_start"])
        phase = np.clip((rel - onset) / max(arrival - onset, 1e-9), 0.0, 1.0)
        out.append((episode, WatchedMotion(primitive, str(target), rel, glove[idx], targets,
                                           np.full((idx.size, 3), np.nan), phase, onset, arrival, float("nan")), a))
    return out


def _no_target(primitive: str) -> str:
    """The target name of a primitive without an object or tray target (``"robot"`` for a take)."""
    return NO_TARGET.get(primitive, "robot")


@dataclass
class ActionRecognition:
    """One held-out action's recognition: the standing answer per observed fraction."""

    episode: int
    motion: WatchedMotion
    answers: list[tuple[str | None, str | None]]

    @property
    def recognised_as(self) -> str:
        """The answer once the whole action was seen (``"none"``: nothing recognised)."""
        return self.answers[-1][0] or "none"

    @property
    def recognised_at_fraction(self) -> float | None:
        """The smallest observed fraction from which the answer is the final one (None if none)."""
        final = self.answers[-1][0]
        if final is None:
            return None
        k = len(self.answers)
        while k > 0 and self.answers[k - 1][0] == final:
            k -= 1
        return FRACTIONS[k]


@dataclass
class FoldRecognition:
    """Recognition of every watched action by a recogniser learned from the other folds."""

    actions: list[ActionRecognition]
    ms_per_frame: float | None
    n_trained: dict[str, int]
    skipped: str = ""

    def accuracy(self, *, with_target: bool = False) -> dict[str, float | None]:
        """Share of actions whose standing answer at each fraction is right (``"0.1"`` … ``"1.0"``)."""
        out: dict[str, float | None] = {}
        for j, f in enumerate(FRACTIONS):
            ok = [a.answers[j][0] == a.motion.primitive and (not with_target or a.answers[j][1] == a.motion.target)
                  for a in self.actions]
            out[f"{f:.1f}"] = float(np.mean(ok)) if ok else None
        return out


def recognise_by_folds(watched: Sequence[tuple[int, WatchedMotion]], *, n_folds: int = N_FOLDS,
                       n_basis: int = 6) -> FoldRecognition:
    """Recognise every watched action with a recogniser fitted on the other folds' episodes.

    Episodes go to folds by index modulo ``n_folds``. Primitives with fewer than
    :data:`~kinesym.collab.recognition.MIN_MOTIONS` usable training actions in a fold are left out
    of that fold's recogniser (their held-out actions then count as wrong).
    """
    if n_folds < 2:
        raise InvalidParameterError(f"n_folds must be >= 2, got {n_folds!r}")
    results: list[ActionRecognition | None] = [None] * len(watched)
    cpu_ms: list[float] = []
    trained: dict[str, int] = {}
    skipped = []
    for fold in range(n_folds):
        train = [m for e, m in watched if e % n_folds != fold]
        test = [k for k, (e, _) in enumerate(watched) if e % n_folds == fold]
        if not test:
            continue
        rec = _fit(train, n_basis, trained)
        if rec is None:
            skipped.append(f"fold {fold}: too few training actions")
            for k in test:
                results[k] = ActionRecognition(watched[k][0], watched[k][1], [(None, None)] * len(FRACTIONS))
            continue
        for k in test:
            e, m = watched[k]
            rec.reset(m.targets)
            answers = []
            for t, g in zip(m.t, m.glove, strict=True):
                c0 = time.thread_time()
                r = rec.update(float(t), None if np.any(np.isnan(g)) else g)
                if r.moving:
                    cpu_ms.append(1e3 * (time.thread_time() - c0))
                answers.append((r.primitive, r.target))
            results[k] = ActionRecognition(e, m, answers_at_fractions(m, answers))
    done = [r for r in results if r is not None]
    return FoldRecognition(done, float(np.median(cpu_ms)) if cpu_ms else None, trained, "; ".join(skipped))


def _fit(train: Sequence[WatchedMotion], n_basis: int, trained: dict[str, int]) -> PartnerRecognizer | None:
    """A recogniser of the primitives with enough training actions (None if no primitive has)."""
    by_prim: dict[str, list[WatchedMotion]] = {}
    for m in train:
        by_prim.setdefault(m.primitive, []).append(m)
    usable = []
    for name, ms in by_prim.items():
        if len(ms) >= MIN_MOTIONS:
            usable += ms
            trained[name] = trained.get(name, 0) + len(ms)
    while usable:
        try:
            return PartnerRecognizer(n_basis).fit(usable)
        except InvalidParameterError as exc:  # a primitive with too few motions whose onset is seen
            bad = next((n for n in by_prim if f"primitive {n!r}" in str(exc)), None)
            if bad is None:
                raise
            usable = [m for m in usable if m.primitive != bad]
    return None


__all__ = ["GloveTrack", "FoldRecognition", "TableKnowledge", "recognise_by_folds", "watched_actions"]
