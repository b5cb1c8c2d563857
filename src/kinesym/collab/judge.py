"""The collaborative episode's judge: ground truth at the end, and the partner's record.

Only this module (and the skills' judges) reads the simulator's ground truth, always inside
``scene.judging()``. :func:`judge_episode` says whether every object rests in its tray at the
end (the task's targets), and gathers what the report needs about the partner: the primitives
it ran (:class:`~kinesym.sim.partner_motion.PartnerAction`), the requests it heard and how it
answered (:class:`~kinesym.collab.partner.RequestRecord`), the PyBullet contact points between
a robot link and a partner link outside an exchange
(:meth:`~kinesym.sim.collab_partner.ContactRecord.outside_exchange`) and the smallest
robot–partner distance.

Recognition of the partner's primitives from the camera fills ``recognised_as`` and
``recognised_at_fraction`` of each action; until a recogniser is given, :func:`no_recognition`
leaves them ``None`` (the report says so in ``recognition_source``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Observed fractions at which recognition accuracy is reported.
FRACTIONS = tuple(round(0.1 * k, 1) for k in range(1, 11))

#: ``recognise(actions) -> [(recognised_as, recognised_at_fraction), ...]`` (one per action).
Recognise = Callable[[Sequence[Any]], list[tuple[str | None, float | None]]]


def no_recognition(actions: Sequence[Any]) -> list[tuple[str | None, float | None]]:
    """The path taken while no recogniser of the partner's primitives is given: nothing recognised."""
    return [(None, None) for _ in actions]


@dataclass
class EpisodeJudgement:
    """The judge's verdict on one episode and the partner's record (the report's per-episode keys)."""

    success: bool
    reason: str
    where: dict[str, str | None]
    partner_actions: list[dict[str, Any]] = field(default_factory=list)
    requests: list[dict[str, Any]] = field(default_factory=list)
    contacts_outside_exchange: int = 0
    min_partner_distance_m: float = float("inf")
    #: The episode's start on the world clock (s); the action and request times count from it.
    t0: float = 0.0


def judge_episode(scene: Any, targets: dict[str, str], recognise: Recognise = no_recognition) -> EpisodeJudgement:
    """Ground-truth verdict: every object of ``targets`` resting in its tray (module docstring)."""
    with scene.judging():
        where = {c: scene.region_of(c) for c in targets if c in scene.colors}
        wrong = [f"{c} in {w or 'no tray'} (not {targets[c]})" for c, w in where.items() if w != targets[c]]
        partner = scene.partner
        actions = list(partner.actions)
        labels = recognise(actions)
        t0 = partner.t0
        rows = [{"primitive": a.primitive, "target": a.target, "t_start": round(a.t_start - t0, 3),
                 "t_end": None if a.t_end is None else round(a.t_end - t0, 3), "recognised_as": r,
                 "recognised_at_fraction": f}
                for a, (r, f) in zip(actions, labels, strict=True)]
        policy = partner.policy
        requests = [r.to_dict(t0) for r in getattr(policy, "requests", [])]
        return EpisodeJudgement(not wrong, "; ".join(wrong), where, rows, requests,
                                partner.record.outside_exchange(), float(partner.record.min_distance_m), float(t0))


def recognition_accuracy(judgements: Sequence[EpisodeJudgement]) -> dict[str, float | None]:
    """Share of actions recognised correctly once ``f`` of each was observed, per fraction ``"0.1"`` … ``"1.0"``.

    An action counts as recognised at ``f`` when its ``recognised_as`` is its primitive and its
    ``recognised_at_fraction`` is at most ``f``; None where no action carries a recognition.
    """
    rows = [a for j in judgements for a in j.partner_actions if a["recognised_as"] is not None]
    out: dict[str, float | None] = {}
    for f in FRACTIONS:
        if not rows:
            out[f"{f:.1f}"] = None
            continue
        ok = [a["recognised_as"] == a["primitive"] and a["recognised_at_fraction"] is not None
              and a["recognised_at_fraction"] <= f + 1e-9 for a in rows]
        out[f"{f:.1f}"] = float(sum(ok) / len(ok))
    return out
