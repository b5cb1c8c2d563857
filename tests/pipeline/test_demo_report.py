"""The demo report's contract: the headline is the executed reach mode, every figure names its mode."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import InvalidParameterError
from kinesym.io import to_json
from kinesym.pipeline import (
    DEFINITIONS,
    DemoConfig,
    ModeResult,
    TrialResult,
    demo_placements,
    summarize,
    trial_placements,
)


def _trial(pure: bool, corrected: bool | None, mode: str, region: str = "inside") -> TrialResult:
    modes = {"pure_promp": ModeResult(pure, "" if pure else "not lifted", 0.004 if pure else 0.03, midpoint_error_m=0.02)}
    if corrected is not None:
        modes["corrected"] = ModeResult(corrected, "" if corrected else "dropped", 0.001, midpoint_error_m=0.021)
    return TrialResult([0.6, -0.3, -0.15], "vertical", 0.1, region, mode, modes)


@pytest.mark.parametrize("ik", [False, True])
def test_success_rate_and_trial_success_are_those_of_the_executed_mode(ik):
    cfg = DemoConfig(n_demos=3, n_trials=4, ik_correction=ik)
    mode = cfg.reach_mode
    # pure ProMP and corrected disagree on purpose, so a headline from the wrong mode would show
    rows = [_trial(True, False if ik else None, mode), _trial(False, True if ik else None, mode),
            _trial(False, True if ik else None, mode, "outside"), _trial(True, True if ik else None, mode, "outside")]
    summary = summarize(cfg, [], rows, 1.0)
    assert summary.reach_mode == mode == ("promp+ik" if ik else "promp") and summary.trials == rows
    report = json.loads(to_json(summary.to_dict()))  # what report.json holds
    assert list(report)[:12] == ["target", "workspace", "reach_mode", "n_demos", "n_demos_requested", "n_trials",
                                 "success_rate", "success_rate_pure_promp", "correction", "median_grasp_error_m",
                                 "median_grasp_error_m_pure_promp", "seconds"]
    assert report["median_midpoint_error_m"] == (0.021 if ik else 0.02)  # every task here measured midpoints
    key = "corrected" if ik else "pure_promp"
    for row in report["trials"]:
        assert row["reach_mode"] == mode
        assert row["success"] == row[key]["success"]
        assert row["grasp_error_m"] == row[key]["grasp_error_m"]
        assert ("corrected" in row) == ik  # the IK-corrected reach runs only when asked for
    assert report["success_rate"] == np.mean([r[key]["success"] for r in report["trials"]])
    assert report["success_rate_pure_promp"] == 0.5
    if ik:
        assert report["success_rate"] == report["success_rate_promp_ik"] == 0.75
        assert report["median_grasp_error_m"] == report["median_grasp_error_m_promp_ik"] == 0.001
    else:
        assert "success_rate_promp_ik" not in report and report["success_rate"] == 0.5
        assert report["median_grasp_error_m"] == report["median_grasp_error_m_pure_promp"]
    assert report["by_region"] == ({"inside": 0.5, "outside": 1.0} if ik else {"inside": 0.5, "outside": 0.5})
    for name in ("reach_mode", "success_rate", "pure_promp", "corrected"):
        assert name in report["definitions"] and summary.definitions is DEFINITIONS


def test_a_trial_that_never_executed_fails_with_its_reason():
    row = TrialResult([0.6, -0.3, -0.15], "vertical", 0.0, "inside", "promp", reason="ObjectNotFound: no green pixels")
    d = row.to_dict()
    assert d["success"] is False and d["grasp_error_m"] is None and d["failure_reason"].startswith("ObjectNotFound")


def test_workspaces_set_the_regions_and_demo_counts():
    paper, table = DemoConfig(), DemoConfig(workspace="table")
    assert (paper.n_demos, table.n_demos) == (18, 36)
    assert paper.x_range == (0.56, 0.72) and table.y_range == (-0.65, 0.10)
    assert table.x_range == (0.49, 0.75)  # the table's near edge is at 0.44 m: objects stand 5 cm inside it
    assert table.yaw_deg == 180.0 and DemoConfig(workspace="table", n_demos=20).n_demos == 20
    trials = trial_placements(DemoConfig(workspace="table", n_trials=30))
    xy = np.array([(p.x, p.y) for p, _ in trials])
    assert np.ptp(xy[:, 0]) >= 0.25 and np.ptp(xy[:, 1]) >= 0.6  # the span
    regions = [r for _, r in trials]
    assert regions.count("between") == 15 and regions.count("anywhere") == 15
    assert {p.orientation for p, _ in trials} == {"vertical", "horizontal"}
    yaws = np.array([p.yaw for p, _ in trials])
    assert np.ptp(yaws) > np.radians(200)  # any yaw, not the paper's ±60°
    demos = np.array([(p.x, p.y) for p in demo_placements(table)])
    for (_, region), (x, y) in zip(trials, xy, strict=True):
        if region == "between":  # near the midpoint of two demonstrated positions, not on one
            d = np.sort(np.linalg.norm(demos - (x, y), axis=1))
            assert d[0] > 1e-3 and d[0] < 0.2


@pytest.mark.parametrize("bad", [{"workspace": "kitchen"}, {"model": "gmm"}, {"context": "pixels"},
                                 {"yaw_deg": 200.0}])
def test_bad_demo_options_raise(bad):
    with pytest.raises(InvalidParameterError):
        DemoConfig(n_demos=3, **bad)


def test_cli_ik_correction_reports_promp_ik_and_judges_the_corrected_reach(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["demo", "--demos", "4", "--trials", "2", "--width", "160", "--height", "120", "--ik-correction",
                 "--model", "promp", "--out", str(out), "--json", "--seed", "2"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    report = json.loads((out / "report.json").read_text())
    assert report["reach_mode"] == summary["reach_mode"] == "promp+ik" and report["correction"] is True
    assert report["model"]["kind"] == "promp"
    for trial in report["trials"]:
        if "corrected" in trial:
            assert trial["success"] == trial["corrected"]["success"] and "pure_promp" in trial
    assert report["success_rate"] == np.mean([t["success"] for t in report["trials"]])
