"""The collab job's execution stage: closed-loop episodes on unseen layouts, judged from physics,
with the robot watching its partner through the chest camera.

:func:`execute_episodes` plans and executes each episode (value-iteration policy, replanning from
the perceived state), the judge says whether every object rests in its tray, and the partner's
record (its actions, the requests and answers, contacts outside an exchange) goes into the
episode's report. While an episode runs, the robot's chest camera watches the partner at 15 Hz
(:class:`~kinesym.collab.partner_watching.GloveTrack`); :func:`recognise_partner` afterwards
recognises every partner action with ProMPs learned from the other episodes' actions and writes
``recognised_as`` / ``recognised_at_fraction`` into the episodes' rows.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.errors import PlanningError

if TYPE_CHECKING:
    from kinesym.collab.partner_watching import FoldRecognition
    from kinesym.pipeline.collab import CollabConfig, CollabEpisode, Progress, _Film

#: Episode ``i`` of a run with seed ``S`` is laid out from seed ``EVAL_SEED_BASE + 1000 S + i``
#: (training episodes use spawned seed sequences).
EVAL_SEED_BASE = 1_000_000


def execute_episodes(domain, model, problem, names: dict[str, str], config: CollabConfig,
                     progress: Progress | None = None, *, film: _Film | None = None,
                     judged: list | None = None, tracks: list | None = None) -> list[CollabEpisode]:
    """Plan and execute ``config.episodes`` episodes closed loop on unseen layouts; each judged from physics.

    ``judged`` collects each episode's :class:`~kinesym.collab.judge.EpisodeJudgement`, ``tracks``
    each episode's :class:`~kinesym.collab.partner_watching.GloveTrack` (the partner is watched
    only when ``tracks`` is given).
    """
    from kinesym.collab.judge import judge_episode
    from kinesym.collab.partner_watching import GloveTrack
    from kinesym.pipeline.collab import CollabEpisode, _stage
    from kinesym.planning import make_controller, plan
    from kinesym.planning.execute import run_episode
    from kinesym.symbols.ppddl import abstraction

    abstract = abstraction(model, names)
    controller = make_controller(problem, config.planner)
    episodes = []
    _stage(progress, "plan and execute", 0, config.episodes)
    for i in range(config.episodes):
        seed = EVAL_SEED_BASE + 1000 * config.seed + i
        t0 = time.perf_counter()
        domain.on_frame = None if film is None else (lambda frame, label, _i=i: film.record(_i, frame, label))
        scene = domain.scene
        try:
            if film is not None:
                film.start_view(scene, i)
            s0 = domain.reset(seed)
            if tracks is not None:
                track = GloveTrack(scene.colors, carrying=lambda _s=scene: _grasp_if_carrying(_s))
                tracks.append(track)
                scene.watch_partner(track)
            try:
                found = plan(problem, config.planner, init=abstract(s0))
                planned, p_goal = list(found.plan), float(found.success_probability)
            except PlanningError as exc:
                planned, p_goal = [f"(no plan: {exc})"], 0.0
            ep = run_episode(_Resumed(domain, s0), controller, abstract, seed, config.max_options)
        finally:
            domain.on_frame = None
            scene.watch_partner(None)
        verdict = judge_episode(scene, domain.task.targets)
        if judged is not None:
            judged.append(verdict)
        episodes.append(CollabEpisode(config.task, seed, domain.layout.to_dict(), planned, p_goal, verdict.success,
                                      _reason(verdict.reason, ep.reason), list(ep.options), list(domain.outcomes),
                                      time.perf_counter() - t0, perceived_goal=bool(ep.success),
                                      partner_actions=verdict.partner_actions, requests=verdict.requests,
                                      contacts_outside_exchange=verdict.contacts_outside_exchange,
                                      min_partner_distance_m=verdict.min_partner_distance_m,
                                      fluency=episode_fluency(domain.outcomes, verdict.partner_actions).to_dict()))
        if tracks is not None:
            tracks[-1].t0 = verdict.t0
        if film is not None:
            film.keep_if_first_success(episodes[-1], i, scene)
        _stage(progress, "plan and execute", i + 1, config.episodes)
    return episodes


def _reason(judged: str, executor: str) -> str:
    """The judge's reason for a failed episode and why the executor stopped (``"goal"`` when it thought it done)."""
    return f"{judged} (executor: {executor})" if judged else executor


#: Partner primitives that are not work on the task (Hoffman's human idle time counts them as idle).
NOT_TASK_WORK = ("idle", "rest")
#: Robot options that are waiting, not acting (a request: the signal, then the arm still, looking).
ROBOT_WAITS = ("request_",)


def episode_fluency(outcomes: list, partner_actions: list[dict]) -> Any:
    """Hoffman's fluency metrics (:func:`kinesym.collab.fluency.fluency`) of one episode's timeline.

    The robot acts while one of its options runs (a request's wait is idle), the partner while one
    of its task primitives runs (reach, place, take, offer); the task spans from the episode's
    start to the end of the last of them.
    """
    from kinesym.collab.fluency import HUMAN, ROBOT, Activity, fluency

    acts = []
    for o in outcomes:
        start = o.extra.get("t_start")
        if start is not None and not o.option.startswith(ROBOT_WAITS):
            acts.append(Activity(ROBOT, float(start), float(start) + float(o.seconds), o.option))
    ends = [float(o.extra["t_start"]) + float(o.seconds) for o in outcomes if o.extra.get("t_start") is not None]
    for a in partner_actions:
        if a["t_end"] is not None and a["primitive"] not in NOT_TASK_WORK:
            acts.append(Activity(HUMAN, float(a["t_start"]), float(a["t_end"]), a["primitive"]))
    t_end = max([x.end_s for x in acts] + ends, default=0.0)
    return fluency(acts, 0.0, t_end)


def _grasp_if_carrying(scene: Any) -> np.ndarray | None:
    """The robot's grasp point from its joints while it believes it carries an object (proprioception)."""
    if scene.carry is None:
        return None
    return np.asarray(scene.world.robot.grasp_pose()[0], float)


def table_knowledge(scene: Any) -> Any:
    """Where the partner may put an object, as the robot knows the table: the trays' centres, the
    pass zone in its own reach and the partner's free table beside its tray, at resting height."""
    from kinesym.collab.partner import PASS_X, PASS_Y, TAKE_BACK_X, TAKE_BACK_Y
    from kinesym.collab.partner_watching import TableKnowledge
    from kinesym.sim.collab_layout import OBJECT_HEIGHT_M
    from kinesym.sim.world import TABLE_TOP_Z

    z = TABLE_TOP_Z + OBJECT_HEIGHT_M / 2
    places = {n: np.array([r.centre[0], r.centre[1], z]) for n, r in {**scene.regions, **scene.partner_regions}.items()}
    places["robot"] = np.array([np.mean(PASS_X), np.mean(PASS_Y), z])
    places["table"] = np.array([np.mean(TAKE_BACK_X), np.mean(TAKE_BACK_Y), z])
    return TableKnowledge(places)


def recognise_partner(episodes: list[CollabEpisode], tracks: list, scene: Any) -> FoldRecognition:
    """Recognise every partner action of ``episodes`` from the watched ``tracks`` (module docstring);
    fills each action row's ``recognised_as`` and ``recognised_at_fraction``."""
    from kinesym.collab.partner_watching import recognise_by_folds, watched_actions

    table = table_knowledge(scene)
    watched, rows = [], []
    for i, (ep, track) in enumerate(zip(episodes, tracks, strict=True)):
        for row in ep.partner_actions:  # an action too short to watch (under 3 frames) is not recognised
            if row["t_end"] is not None:
                row["recognised_as"], row["recognised_at_fraction"] = "none", None
        cut = watched_actions(track, ep.partner_actions, table, i)
        watched += [(e, m) for e, m, _ in cut]
        rows += [row for _, _, row in cut]
    result = recognise_by_folds(watched)
    for row, rec in zip(rows, result.actions, strict=True):
        row["recognised_as"] = rec.recognised_as
        row["recognised_at_fraction"] = rec.recognised_at_fraction
    return result


class _Resumed:
    """A domain whose next ``reset`` returns the state it is already in (the start was perceived)."""

    def __init__(self, domain, s0: np.ndarray) -> None:
        self._domain, self._s0 = domain, s0
        self.options = domain.options

    def reset(self, seed: int) -> np.ndarray:  # noqa: ARG002 - the episode was reset by the caller
        return self._s0

    def available(self, s):
        return self._domain.available(s)

    def step(self, option):
        return self._domain.step(option)

    def is_goal(self, s):
        return self._domain.is_goal(s)
