"""Per-skill success and cost over random layouts (what the skills' report numbers are).

Protocol for layout seed ``s`` (``Layout.random(s, n_far=0)``, so every object is in reach):

1. ``pick`` object ``s % 3``;
2. if it was picked: ``place`` it in ``left_tray``/``right_tray`` (even ``s``, alternating) or
   ``give`` it to the partner (odd ``s``) — these run on the robot's own pick, as in a task;
3. the same layout again with object ``(s + 1) % 3`` in the partner's hand: ``take``.

Success is each skill's physics judge; ``wall_s`` is the wall-clock time of one execution
(perception, conditioning and 240 Hz physics), ``cpu_s`` its CPU time (what the wall time
would be on an idle core), ``sim_s`` its simulated duration.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable

import numpy as np

from kinesym.sim.collab_scene import CollabScene, Layout
from kinesym.skills.library import SkillLibrary
from kinesym.skills.skill import SkillOutcome


def evaluate(library: SkillLibrary, scene: CollabScene, seeds: Iterable[int],
             on_outcome: Callable[[int, str, SkillOutcome], None] | None = None) -> dict:
    """Run the protocol on each layout seed; per skill: ``n``, ``success_rate``, ``reasons``,
    ``wall_s_median``, ``wall_s_max``, ``cpu_s_median``, ``sim_s_median``."""
    runs: dict[str, list[SkillOutcome]] = {name: [] for name in ("pick", "place", "give", "take")}

    def run(seed: int, name: str, **args) -> SkillOutcome:
        out = library.run(name, scene, **args)
        runs[name].append(out)
        if on_outcome is not None:
            on_outcome(seed, name, out)
        return out

    for seed in seeds:
        layout = Layout.random(int(seed), n_far=0)
        scene.reset(layout)
        if run(seed, "pick", color=layout.objects[seed % 3].color).success:
            if seed % 2 == 0:
                run(seed, "place", region=scene.region_names[(seed // 2) % len(scene.region_names)])
            else:
                run(seed, "give")
        scene.reset(layout)
        scene.hold_out(layout.objects[(seed + 1) % 3].color, layout.hand)
        scene.step(24)
        run(seed, "take")
    return {name: summarize(outs) for name, outs in runs.items() if outs}


def summarize(outcomes: list[SkillOutcome]) -> dict:
    """Success rate, failure reasons and times of a list of outcomes."""
    wall = [o.wall_s for o in outcomes]
    cpu = [np.nan if o.cpu_s is None else o.cpu_s for o in outcomes]
    return {
        "n": len(outcomes),
        "success_rate": float(np.mean([o.success for o in outcomes])),
        "reasons": dict(Counter(o.reason for o in outcomes if not o.success)),
        "wall_s_median": float(np.nanmedian(wall)),
        "wall_s_max": float(np.nanmax(wall)),
        "cpu_s_median": float(np.nanmedian(cpu)) if not np.all(np.isnan(cpu)) else None,
        "sim_s_median": float(np.median([o.duration_s for o in outcomes])),
    }
