"""report.json of ``kinesym handover``: the contract keys, paired fluency, figures (no physics)."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from kinesym.io import to_json
from kinesym.pipeline.handover_report import HandoverReport, HandoverTrial, paired, summarize
from kinesym.pipeline.handover_run import HandoverConfig, phase_error
from kinesym.plots.handover import plot_fluency, plot_phase, write_gif

TRIAL_KEYS = {"direction", "speed_factor", "success", "reason", "phase_error", "handover_s", "human_idle_s",
              "robot_idle_s", "min_human_distance_m"}


class _Model:
    n_demos = 18


def _result(direction, mode, speed, handover, idle, ok=True):
    track = tuple((z, z + 0.01) for z in np.linspace(0.0, 1.0, 12))
    return HandoverTrial(direction, mode, speed, ok, "" if ok else "timeout", phase_error(list(track)), handover, idle,
                       0.5, 0.05, 1.0, 0.8, track if mode != "wait_then_reach" else ())


def _results():
    out = []
    for d in ("give", "take"):
        for k, speed in enumerate((0.7, 1.0, 1.5)):
            out.append(_result(d, "interaction_promp", speed, 1.4, 0.1))
            out.append(_result(d, "no_phase_estimation", speed, None if k == 0 else 1.6, None if k == 0 else 0.2,
                               ok=k != 0))
            out.append(_result(d, "wait_then_reach", speed, 2.4, 1.0))
    return out


def test_report_has_the_contract_keys():
    summary = summarize(HandoverConfig(), {"give": _Model(), "take": _Model()}, _results(), 12.0)
    assert isinstance(summary, HandoverReport) and summary.n_demos == 36 and summary.success_rate == 1.0
    report = json.loads(to_json(summary.to_dict()))  # what report.json holds
    assert list(report) == ["mode", "reach_mode", "robot", "n_demos", "n_demos_by_direction", "success_rate",
                            "success_rate_by_direction", "median_phase_error", "human_idle_s", "handover_s",
                            "min_human_distance_m", "median_update_ms", "median_locate_ms", "trials", "baselines",
                            "paired", "baseline_trials", "by_direction", "seconds", "config", "definitions"]
    assert report["n_demos"] == 36 and report["success_rate"] == 1.0 and report["robot"] == "baxter"
    assert all(set(t) == TRIAL_KEYS for t in report["trials"]) and len(report["trials"]) == 6
    assert set(report["baselines"]) == {"wait_then_reach", "no_phase_estimation"}
    for b in report["baselines"].values():
        assert {"success_rate", "human_idle_s", "handover_s"} <= set(b)
    assert report["baselines"]["no_phase_estimation"]["success_rate"] == 4 / 6
    assert abs(report["median_phase_error"] - 0.01) < 1e-9
    # by direction, the phase-estimating modes carry their median phase error; wait_then_reach has none
    give = report["by_direction"]["give"]
    assert abs(give["interaction_promp"]["median_phase_error"] - 0.01) < 1e-9
    assert "median_phase_error" in give["no_phase_estimation"] and "median_phase_error" not in give["wait_then_reach"]
    assert "median_phase_error" not in report["baselines"]["no_phase_estimation"]
    assert report["paired"]["all"] == {"n_trials": 4, **{m: {"handover_s": h, "human_idle_s": i, "robot_idle_s": 0.5}
                                                         for m, h, i in (("interaction_promp", 1.4, 0.1),
                                                                         ("no_phase_estimation", 1.6, 0.2),
                                                                         ("wait_then_reach", 2.4, 1.0))}}


def test_paired_comparison_uses_only_trials_every_mode_exchanged():
    p = paired(_results())
    assert p.n_trials == 4  # the two failures drop their motions for every mode
    assert p.means["interaction_promp"]["handover_s"] == 1.4 and p.means["no_phase_estimation"]["handover_s"] == 1.6


def test_phase_error_counts_only_from_30_percent():
    assert phase_error([(0.1, 0.5), (0.2, 0.9)]) is None
    assert abs(phase_error([(0.1, 0.5), (0.4, 0.45), (0.6, 0.5)]) - 0.075) < 1e-12


def test_figures_and_gif_are_written(tmp_path):
    results = _results()
    report = summarize(HandoverConfig(), {"give": _Model(), "take": _Model()}, results, 1.0)
    assert plot_phase(results, tmp_path / "phase.png").stat().st_size > 1000
    assert plot_fluency(report.by_direction, tmp_path / "fluency.png",
                        paired={d: report.paired[d] for d in ("give", "take")}).stat().st_size > 1000
    frames = [(k / 15, np.full((12, 16, 3), 10 * k, np.uint8)) for k in range(5)]
    gif = write_gif(frames, tmp_path / "h.gif")
    assert Image.open(gif).n_frames == 5


def test_report_names_the_reach_mode_that_ran():
    models = {"give": _Model(), "take": _Model()}
    with_ik = summarize(HandoverConfig(), models, _results(), 12.0)
    alone = summarize(HandoverConfig(goal_correction=False), models, _results(), 12.0)
    assert with_ik.reach_mode == "interaction_promp+ik_goal"
    assert alone.reach_mode == "interaction_promp"
    assert "reach_mode" in with_ik.definitions and with_ik.to_dict()["reach_mode"] == with_ik.reach_mode
