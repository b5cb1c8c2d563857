"""``kinesym symbols collect|learn`` and ``kinesym domains render`` end to end."""

from __future__ import annotations

import json

from kinesym.cli import main
from kinesym.io import load_json
from kinesym.symbols import OptionDataset, SymbolicModel


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_collect_then_learn_from_the_file(tmp_path, capsys):
    data_path = tmp_path / "d.npz"
    assert main(["symbols", "collect", "--domain", "playroom", "--samples", "2000", "--seed", "9",
                 "--out", str(data_path)]) == 0
    assert _last_json(capsys)["samples"] == 2000
    assert len(OptionDataset.load(data_path)) == 2000
    out = tmp_path / "model"
    assert main(["symbols", "learn", "--domain", "playroom", "--data", str(data_path), "--seed", "9",
                 "--out", str(out), "--plot"]) == 0
    payload = _last_json(capsys)
    model = SymbolicModel.load(out)
    stats = load_json(out / "stats.json", "symbols-stats")
    assert payload["n_operators"] == stats["n_operators"] == len(model.operators)
    assert (out / "plots" / "factor_table.png").stat().st_size > 0
    assert (out / "domain.ppddl").is_file()
    # 2 000 samples rarely make the monkey cry twice: then no symbol describes ``cry`` and
    # the goal is refused (named in the warning) rather than approximated
    assert (out / "problem.pddl").is_file() or "cry" in payload["warning"]
    assert "seconds" not in stats  # timings are in the report, so identical runs write identical files
    assert all(k in payload["seconds_by_stage"] for k in ("partition", "symbols", "initiation", "operators"))


def test_bad_inputs_exit_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"garbage")
    out = tmp_path / "model"
    assert main(["symbols", "learn", "--domain", "playroom", "--data", str(bad), "--out", str(out)]) == 2
    assert "error" in capsys.readouterr().err
    data_path = tmp_path / "t.npz"
    assert main(["symbols", "collect", "--domain", "treasure", "--samples", "50", "--out", str(data_path)]) == 0
    capsys.readouterr()
    assert main(["symbols", "learn", "--domain", "playroom", "--data", str(data_path), "--out", str(out)]) == 2
    assert "treasure" in capsys.readouterr().err
    assert main(["symbols", "collect", "--domain", "playroom", "--samples", "0", "--out", str(data_path)]) == 2


def test_render_writes_a_png(tmp_path, capsys):
    for domain in ("treasure", "playroom"):
        png = tmp_path / f"{domain}.png"
        assert main(["domains", "render", "--domain", domain, "--out", str(png), "--steps", "5"]) == 0
        assert png.read_bytes()[:4] == b"\x89PNG"
        assert _last_json(capsys)["domain"] == domain
