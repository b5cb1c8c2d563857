"""How early the recogniser is right: accuracy against the fraction of the motion observed, cost per frame.

For each held-out :class:`~kinesym.sim.partner_watch.WatchedMotion` the recogniser is reset with
the motion's candidate targets and fed every camera frame from the start of the recording (the
pause included). At observed fraction ``f`` the answer is the recognition of the last frame at
or before ``onset + f × duration`` (true onset and duration: the judge's ground truth); it is
right when both the primitive and the target are the motion's. Before the onset detector fires
there is no answer, which counts as wrong.

The cost is the CPU time (``time.thread_time``) of :meth:`PartnerRecognizer.update`, median over
the frames at which a movement is in progress (frames at rest cost microseconds and would hide it).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.sim.partner_watch import WatchedMotion

#: Observed fractions reported (keys ``"0.1"`` … ``"1.0"``).
FRACTIONS = tuple(round(0.1 * k, 1) for k in range(1, 11))


@dataclass(frozen=True)
class RecognitionAccuracy:
    """Accuracy (primitive and target right) per observed fraction, and the cost per frame.

    Attributes
    ----------
    accuracy : dict of str to float
        ``{"0.1": acc, …, "1.0": acc}`` over all motions.
    ms_per_frame : float
        Median CPU milliseconds of one update while a movement is in progress.
    by_primitive : dict of str to dict of str to float
        The same accuracy per true primitive.
    primitive_accuracy : dict of str to float
        Accuracy of the primitive alone (target ignored), per fraction.
    n_motions : int
    ms_wall_per_frame : float
        Median wall-clock milliseconds (inflated on a loaded machine).
    """

    accuracy: dict[str, float]
    ms_per_frame: float
    by_primitive: dict[str, dict[str, float]] = field(default_factory=dict)
    primitive_accuracy: dict[str, float] = field(default_factory=dict)
    n_motions: int = 0
    ms_wall_per_frame: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        """``{"0.1": acc, …, "1.0": acc, "ms_per_frame": ms}``."""
        return {**self.accuracy, "ms_per_frame": self.ms_per_frame}

    def report_fields(self) -> dict[str, Any]:
        """The collab report's top-level keys: ``recognition`` and ``recognition_ms_per_frame``."""
        return {"recognition": dict(self.accuracy), "recognition_ms_per_frame": self.ms_per_frame}


def answers_at_fractions(motion: WatchedMotion, answers: Sequence[tuple[str | None, str | None]],
                         fractions: Sequence[float] = FRACTIONS) -> list[tuple[str | None, str | None]]:
    """The answer (primitive, target) standing at each observed fraction of ``motion`` (module docstring)."""
    duration = motion.arrival_s - motion.onset_s
    out = []
    for f in fractions:
        i = int(np.searchsorted(motion.t, motion.onset_s + f * duration + 1e-9, side="right")) - 1
        out.append(answers[i] if i >= 0 else (None, None))
    return out


def evaluate(
    update: Callable[[WatchedMotion], Callable[[float, np.ndarray | None], tuple[str | None, str | None, bool]]],
    motions: Sequence[WatchedMotion],
    fractions: Sequence[float] = FRACTIONS,
) -> RecognitionAccuracy:
    """Accuracy per observed fraction and cost per frame of any recogniser (module docstring).

    Parameters
    ----------
    update : callable
        ``update(motion)`` starts a stream for ``motion`` (its targets) and returns
        ``step(t, glove) -> (primitive, target, moving)`` for one frame.
    motions : sequence of WatchedMotion
        Held-out motions.
    fractions : sequence of float
    """
    if not motions:
        raise InvalidParameterError("evaluate needs at least one watched motion")
    right = np.zeros((len(motions), len(fractions)), bool)
    right_prim = np.zeros_like(right)
    cpu, wall = [], []
    for k, m in enumerate(motions):
        step = update(m)
        answers = []
        for t, g in zip(m.t, m.glove, strict=True):
            c0, w0 = time.thread_time(), time.perf_counter()
            prim, target, moving = step(float(t), None if np.any(np.isnan(g)) else g)
            if moving:
                cpu.append(1e3 * (time.thread_time() - c0))
                wall.append(1e3 * (time.perf_counter() - w0))
            answers.append((prim, target))
        for j, (prim, target) in enumerate(answers_at_fractions(m, answers, fractions)):
            right_prim[k, j] = prim == m.primitive
            right[k, j] = right_prim[k, j] and target == m.target
    keys = [f"{f:.1f}" for f in fractions]
    names = sorted({m.primitive for m in motions})
    by_prim = {}
    for name in names:
        rows = np.array([m.primitive == name for m in motions])
        by_prim[name] = dict(zip(keys, right[rows].mean(axis=0).round(4).tolist(), strict=True))
    return RecognitionAccuracy(
        accuracy=dict(zip(keys, right.mean(axis=0).round(4).tolist(), strict=True)),
        ms_per_frame=float(np.median(cpu)) if cpu else float("nan"),
        by_primitive=by_prim,
        primitive_accuracy=dict(zip(keys, right_prim.mean(axis=0).round(4).tolist(), strict=True)),
        n_motions=len(motions),
        ms_wall_per_frame=float(np.median(wall)) if wall else float("nan"),
    )


def evaluate_recognizer(recognizer: Any, motions: Sequence[WatchedMotion],
                        fractions: Sequence[float] = FRACTIONS) -> RecognitionAccuracy:
    """:func:`evaluate` for a fitted :class:`~kinesym.collab.recognition.PartnerRecognizer`."""

    def start(m: WatchedMotion) -> Callable[[float, np.ndarray | None], tuple[str | None, str | None, bool]]:
        recognizer.reset(m.targets)

        def step(t: float, g: np.ndarray | None) -> tuple[str | None, str | None, bool]:
            rec = recognizer.update(t, g)
            return rec.primitive, rec.target, rec.moving

        return step

    return evaluate(start, motions, fractions)


__all__ = ["FRACTIONS", "RecognitionAccuracy", "answers_at_fractions", "evaluate", "evaluate_recognizer"]
