"""``kinesym collab``: skills → option data → symbols → PPDDL → closed-loop plans in physics.

The whole chain of the collaborative tabletop (:mod:`kinesym.collab`):

1. teach the skills (or load ``skills``) into ``DIR/skills`` — taught once into the skill cache
   and copied from there on later runs;
2. collect option data by random exploration in parallel workers (or load ``data``),
   saved as ``DIR/data.npz``;
3. learn the symbolic model (:func:`kinesym.symbols.learn_model`), nothing hand-coded;
4. write ``DIR/model/`` as a unit (:func:`kinesym.io.atomic_directory`): ``model.npz``,
   ``domain.ppddl``, ``domain.pddl``, ``problem.pddl``, ``problem.json``;
5. plan with value iteration from each episode's perceived start and execute the policy
   closed loop (re-estimating the abstract state after every option, replanning from
   unseen states) on ``episodes`` layouts never used for data.

The partner across the table acts on its own policy (``partner``: ``helpful``, ``busy`` or
``erratic``, :mod:`kinesym.collab.partner`) during data collection and execution alike.

The headline ``success_rate`` is the executed success of that closed-loop mode, judged from
physics by :func:`kinesym.collab.judge.judge_episode` (every object resting in its tray at the
end; the judge alone reads ground truth); ``perceived_goal`` says whether the robot's own goal
test held on its perceived state; ``predicted_success`` is the model's mean probability of
reaching the goal from the episodes' starts. Each episode also reports the partner's actions,
the requests and their answers, robot–partner contacts outside an exchange and the smallest
robot–partner distance; ``recognition`` is the accuracy of recognising the partner's
primitives per observed fraction.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.pipeline.collab_episodes import execute_episodes, recognise_partner
from kinesym.robots import DEFAULT_ROBOT, get_robot_spec

if TYPE_CHECKING:
    from kinesym.collab.runner import OptionOutcome

MAX_OPTIONS = 25
#: How the report's ``recognition`` was measured.
RECOGNITION_SOURCE = ("the chest camera watching the partner at 15 Hz (160x120, glove centroid from colour and "
                      "depth); one ProMP per primitive learned from the other half's episodes (2 folds by episode), "
                      "phase and speed estimated every frame; accuracy = the standing answer's primitive is right "
                      "once that fraction of the action was seen")


@dataclass(frozen=True)
class CollabConfig:
    """Settings of one ``kinesym collab`` run (see the module docstring)."""

    out: Path
    seed: int = 0
    task: str = "sort"
    samples: int = 1000
    episodes: int = 20
    jobs: int = 2
    backend: str = "loky"
    #: Ray only: ``"auto"`` or ``"HOST:PORT"`` of a running cluster (``None``: a local Ray).
    address: str | None = None
    data: Path | None = None
    skills: Path | None = None
    planner: str = "vi"
    max_options: int = MAX_OPTIONS
    colors: tuple[str, ...] = ("green", "blue", "yellow")
    serve: str = "blue"
    regions: tuple[str, ...] = ("left_tray", "right_tray")
    min_samples: int = 5
    #: The robot: a key of :data:`kinesym.robots.ROBOT_SPECS`.
    robot: str = DEFAULT_ROBOT
    #: The partner's own policy profile (:data:`kinesym.collab.partner.PROFILES`).
    partner: str = "helpful"

    def __post_init__(self) -> None:
        get_robot_spec(self.robot)  # an unknown robot is bad input
        for name in ("seed", "samples", "episodes", "jobs", "max_options"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise InvalidParameterError(f"{name} must be an integer, got {v!r}")
        if self.seed < 0 or self.samples < 2 or self.episodes < 1 or self.max_options < 1:
            raise InvalidParameterError("need seed >= 0, samples >= 2, episodes >= 1, max_options >= 1")
        if self.partner not in ("helpful", "busy", "erratic"):
            raise InvalidParameterError(f"partner must be helpful, busy or erratic, got {self.partner!r}")


@dataclass(frozen=True)
class CollabEpisode:
    """One executed episode on an unseen layout."""

    task: str
    seed: int
    layout: dict
    plan: list[str]
    predicted_success: float
    success: bool
    reason: str
    options_executed: list[str]
    outcomes: list[OptionOutcome] = field(default_factory=list)
    seconds: float = 0.0
    perceived_goal: bool = False
    partner_actions: list[dict] = field(default_factory=list)
    requests: list[dict] = field(default_factory=list)
    contacts_outside_exchange: int = 0
    min_partner_distance_m: float = float("inf")
    #: Hoffman's fluency metrics of the episode (:func:`~kinesym.pipeline.collab_episodes.episode_fluency`).
    fluency: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["outcomes"] = [o.to_dict() for o in self.outcomes]
        return d


@dataclass
class CollabResult:
    """What one run produced (``report.json``'s content)."""

    task: str
    seed: int
    n_samples: int
    n_partitions: int
    n_factors: int
    n_symbols: int
    n_operators: int
    success_rate: float
    predicted_success: float
    episodes: list[CollabEpisode]
    seconds: float
    stage_seconds: dict[str, float]
    mode: str = ("closed loop, value-iteration policy, replanning from unseen abstract states; "
                 "success judged from physics (every object in its tray)")
    partner: str = "helpful"
    #: Accuracy of recognising the partner's primitive per observed fraction ("0.1" ... "1.0").
    recognition: dict[str, float | None] = field(default_factory=dict)
    #: The same, counting an action right only when its target (object, tray, the robot) is right too.
    recognition_with_target: dict[str, float | None] = field(default_factory=dict)
    #: Median CPU time of one frame's recognition while the partner moves (ms).
    recognition_ms_per_frame: float | None = None
    recognition_source: str = ""
    #: Training actions per primitive, summed over the folds; how many actions were recognised.
    recognition_trained: dict[str, int] = field(default_factory=dict)
    n_recognised_actions: int = 0
    #: Medians over the episodes of Hoffman's fluency metrics (human and robot idle time, concurrent
    #: activity, functional delay, team time).
    fluency: dict[str, float] = field(default_factory=dict)
    goal: list[str] = field(default_factory=list)
    #: Each learned symbol with a plain-words reading of its grounding (for people, not the planner).
    symbols: dict[str, str] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["episodes"] = [e.to_dict() for e in self.episodes]
        return d


Progress = Callable[[str, int, int], None]


def _stage(progress: Progress | None, name: str, done: int, total: int) -> None:
    if progress is not None:
        progress(name, done, total)


def teach_or_load_skills(config: CollabConfig, progress: Progress | None = None) -> Path:
    """The skill library directory: ``config.skills`` if given, else ``DIR/skills``.

    ``DIR/skills`` is a copy of the library taught from ``config.seed`` in the skill cache
    (:func:`kinesym.collab.cache.cached_skills`): the first run teaches it there, every later
    run with the same skill code and seed reuses it instead of teaching again.
    """
    import shutil

    from kinesym.collab.cache import cached_skills
    from kinesym.io import atomic_directory

    if config.skills is not None:
        if not (Path(config.skills) / "skills.json").is_file():
            raise InvalidParameterError(f"{config.skills}: not a skill library directory (no skills.json)")
        return Path(config.skills)
    path = Path(config.out) / "skills"
    _stage(progress, "teach skills", 0, 1)
    taught = cached_skills(seed=config.seed, robot=config.robot)
    with atomic_directory(path) as tmp:
        for item in sorted(Path(taught).iterdir()):
            if item.is_file():
                shutil.copyfile(item, Path(tmp) / item.name)
    _stage(progress, "teach skills", 1, 1)
    return path


def run_collab(config: CollabConfig, progress: Progress | None = None, *, plots: bool = True) -> CollabResult:
    """Run the chain of the module docstring; writes everything under ``config.out``.

    With ``plots``, also ``DIR/plots/`` (symbol map, plan graph, keyframes, GIF) and
    ``DIR/index.html``.
    """
    from kinesym.collab.fluency import FluencyMetrics, median_fluency
    from kinesym.collab.tasks import read_symbol
    from kinesym.io import atomic_directory, save_json
    from kinesym.pipeline.domains import make_domain
    from kinesym.symbols import OptionDataset, collect, learn_model
    from kinesym.symbols.data import check_dataset_domain
    from kinesym.symbols.ppddl import symbol_pddl_names, write_planning_files

    t_start = time.perf_counter()
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    seconds: dict[str, float] = {}
    t = time.perf_counter()
    skills = teach_or_load_skills(config, progress)
    seconds["skills"] = time.perf_counter() - t
    domain = make_domain("tabletop", task=config.task, colors=config.colors, serve=config.serve,
                         regions=config.regions, skills_dir=str(skills), robot=config.robot,
                         partner=config.partner)

    t = time.perf_counter()
    if config.data is not None:
        data = OptionDataset.load(config.data)
        check_dataset_domain(data, domain)
    else:
        data = collect(domain, config.samples, seed=config.seed, jobs=config.jobs, backend=config.backend,
                       address=config.address,
                       on_progress=lambda d, n: _stage(progress, "collect option data", d, n))
        data.save(out / "data.npz")
    seconds["collect"] = time.perf_counter() - t

    t = time.perf_counter()
    _stage(progress, "learn symbols", 0, 1)
    model = learn_model(data, seed=config.seed, jobs=config.jobs, min_samples=config.min_samples, domain=domain)
    _stage(progress, "learn symbols", 1, 1)
    seconds["learn"] = time.perf_counter() - t

    t = time.perf_counter()
    with atomic_directory(out / "model") as tmp:
        model.save(tmp)
        write_planning_files(model, tmp, domain=domain, seed=config.seed, data=data, ground=domain.goal.ground,
                             n_starts=3)
    seconds["planning_files"] = time.perf_counter() - t
    from kinesym.planning.problem_io import load_problem

    problem, meta = load_problem(out / "model" / "problem.json")
    names = symbol_pddl_names(model)

    t = time.perf_counter()
    film = _Film()
    tracks: list = []
    episodes = execute_episodes(domain, model, problem, names, config, progress, film=film, tracks=tracks)
    seconds["execute"] = time.perf_counter() - t
    t = time.perf_counter()
    _stage(progress, "recognise the partner", 0, 1)
    recognised = recognise_partner(episodes, tracks, domain.scene)
    _stage(progress, "recognise the partner", 1, 1)
    seconds["recognise"] = time.perf_counter() - t
    domain.close()
    stats = model.stats
    result = CollabResult(
        task=config.task, seed=config.seed, n_samples=len(data), n_partitions=stats["n_partitions"],
        n_factors=stats["n_factors"], n_symbols=stats["n_symbols"], n_operators=stats["n_operators"],
        success_rate=float(np.mean([e.success for e in episodes])), partner=config.partner,
        recognition=recognised.accuracy(), recognition_with_target=recognised.accuracy(with_target=True),
        recognition_ms_per_frame=recognised.ms_per_frame, recognition_source=RECOGNITION_SOURCE,
        recognition_trained=recognised.n_trained, n_recognised_actions=len(recognised.actions),
        fluency=median_fluency([FluencyMetrics(**e.fluency) for e in episodes]).to_dict(),
        predicted_success=float(np.mean([e.predicted_success for e in episodes])),
        episodes=episodes, seconds=time.perf_counter() - t_start, stage_seconds=seconds,
        goal=sorted(problem.goal), symbols={sym.name: read_symbol(model, sym, config.robot) for sym in model.symbols},
        files={"model": str(out / "model"), "data": str(config.data or out / "data.npz"), "skills": str(skills)},
    )
    if plots:
        result.files.update(write_figures(out, model, problem, episodes, film, robot=config.robot))
    save_json(out / "report.json", "collab-report", result.to_dict())
    if plots:
        result.files["html"] = str(write_page(out, result))
    return result


class _Film:
    """Keeps the frames of the episode being run, and those of the first successful one."""

    #: Third-person frames are recorded for at most this many episodes (the first success is kept).
    MAX_VIEW_EPISODES = 3
    #: ... and at most this many frames go into the view's GIF (evenly thinned).
    MAX_VIEW_FRAMES = 48

    def __init__(self) -> None:
        self.episode = -1
        self.frames: list[np.ndarray] = []
        self.labels: list[str] = []
        self.kept: tuple[int, list[np.ndarray], list[str]] | None = None
        self.view_kept: list[tuple[float, np.ndarray]] | None = None

    def start_view(self, scene: Any, index: int) -> None:
        """Record the third-person view of episode ``index`` while no success has been kept (a few episodes)."""
        scene.record_view(self.view_kept is None and index < self.MAX_VIEW_EPISODES)

    def record(self, episode: int, frame: Any, label: str) -> None:
        if episode != self.episode:
            self.episode, self.frames, self.labels = episode, [], []
        self.frames.append(np.asarray(frame.rgb))
        self.labels.append(label)

    def keep_if_first_success(self, episode: CollabEpisode, index: int, scene: Any = None) -> None:
        if self.kept is None and episode.success:
            self.kept = (index, list(self.frames), list(self.labels))
            if scene is not None and scene.view_frames and self.view_kept is None:
                frames = scene.view_frames
                pick = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), self.MAX_VIEW_FRAMES)).astype(int))
                self.view_kept = [frames[k] for k in pick]
        if scene is not None:
            scene.record_view(False)


def write_figures(out: Path, model, problem, episodes: list[CollabEpisode], film: _Film, *,
                  robot: str) -> dict[str, str]:
    """The symbol map (with ``robot``'s reach), the plan graph, and keyframes + GIF of the first successful episode."""
    from kinesym.plots.collab import plot_keyframes, plot_symbol_map, write_gif
    from kinesym.plots.planning import plot_plan_graph

    plots = out / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    files = {"symbols_png": plots / "symbols.png", "plan_graph_png": plots / "plan_graph.png"}
    plot_symbol_map(model, files["symbols_png"], robot=robot)
    plot_plan_graph(problem, files["plan_graph_png"], planner="vi")
    if film.kept is not None:
        i, frames, labels = film.kept
        ep = episodes[i]
        files["keyframes_png"] = plots / "keyframes.png"
        files["episode_gif"] = plots / "episode.gif"
        title = f"{ep.task}, episode {i} (seed {ep.seed}): {' -> '.join(ep.options_executed)}"
        plot_keyframes(frames, labels, ep.outcomes, files["keyframes_png"], title=title)
        write_gif(frames, labels, ep.outcomes, files["episode_gif"])
    if film.view_kept:
        from kinesym.report.video import frames_to_gif

        files["episode_view_gif"] = frames_to_gif([rgb for _, rgb in film.view_kept], plots / "episode_view.gif",
                                                  fps=4.0)
    return {k: str(v) for k, v in files.items()}


def write_page(out: Path, result: CollabResult) -> Path:
    """``DIR/index.html`` through :func:`kinesym.report.write_html_report`."""
    from kinesym.report import write_html_report

    headline = [
        ("success_rate", result.success_rate, f"executed success ({result.mode}) over {len(result.episodes)} "
                                               f"unseen layouts with a {result.partner} partner"),
        ("contacts_outside_exchange", sum(e.contacts_outside_exchange for e in result.episodes),
         "robot-partner contact points outside an exchange, all episodes"),
        ("min_partner_distance_m", round(min((e.min_partner_distance_m for e in result.episodes), default=0.0), 3),
         "smallest robot-partner distance"),
        ("recognition_at_half", result.recognition.get("0.5"),
         "partner actions recognised right at half the motion (held-out episodes, chest camera)"),
        ("recognition_ms_per_frame", None if result.recognition_ms_per_frame is None
         else round(result.recognition_ms_per_frame, 2), "median CPU per camera frame of the recogniser"),
        ("concurrent_activity", result.fluency.get("concurrent_activity"),
         "median share of the team time in which robot and partner both act (Hoffman 2019)"),
        ("team_time_s", result.fluency.get("team_time_s"), "median team completion time (simulated s)"),
        ("predicted_success", result.predicted_success, "the learned model's mean probability of reaching the goal"),
        ("n_samples", result.n_samples, "option executions in the data set"),
        ("n_partitions", result.n_partitions, "partitioned options"),
        ("n_symbols", result.n_symbols, "learned symbols"),
        ("n_operators", result.n_operators, "PPDDL operators"),
        ("seconds", round(result.seconds, 1), "wall time of the run"),
    ]
    figures = [Path(result.files[k]) for k in ("symbols_png", "plan_graph_png", "keyframes_png") if k in result.files]
    trials = [{"seed": e.seed, "success": e.success, "reason": e.reason, "options": len(e.options_executed),
               "predicted": round(e.predicted_success, 3), "executed": " ".join(e.options_executed)}
              for e in result.episodes]
    video = next((Path(result.files[k]) for k in ("episode_view_gif", "episode_gif") if k in result.files), None)
    return write_html_report(out, title=f"kinesym collab — {result.task}", headline=headline, figures=figures,
                             trials=trials, video=video,
                             extra={"goal": result.goal, "symbols": result.symbols, "stages_s": result.stage_seconds})
