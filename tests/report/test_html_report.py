"""index.html loads in headless Chromium without console errors, every figure renders, page ≤ 5 MB.

The page is loaded as written, with one probe script prepended to ``<head>`` (a copy, so the
file under test is unchanged): it records ``console.error``/``console.warn`` calls, uncaught
script errors and failed resource loads (capture-phase ``error`` events), and on ``load``
writes them plus every image's rendered box into a ``<pre>`` that ``--dump-dom`` returns.
Chromium's own console log (``--enable-logging=stderr``: lines with ``:CONSOLE``) is checked
too. A broken page is fed through the same harness to show the probe does catch errors.
"""

from __future__ import annotations

import html
import io
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from kinesym.errors import InvalidParameterError  # noqa: E402
from kinesym.report import MAX_PAGE_BYTES, write_html_report  # noqa: E402

_PROBE = """<script>
window.__errs = [];
["error", "warn"].forEach(function (level) {
  var orig = console[level];
  console[level] = function () {
    window.__errs.push("console." + level + ": " + Array.prototype.join.call(arguments, " "));
    orig.apply(console, arguments);
  };
});
window.addEventListener("error", function (e) {
  var t = e.target;
  window.__errs.push(t && t !== window ? "resource " + t.tagName + " " + String(t.src || t.href).slice(0, 60)
                                       : "script: " + e.message);
}, true);
window.addEventListener("load", function () {
  var out = {errors: window.__errs, images: [],
             resources: performance.getEntriesByType("resource").map(function (r) { return r.name.slice(0, 80); })};
  document.querySelectorAll("img, video").forEach(function (el) {
    var r = el.getBoundingClientRect();
    out.images.push({cls: el.className, w: r.width, h: r.height, natural: el.naturalWidth || el.videoWidth || 0});
  });
  var pre = document.createElement("pre");
  pre.id = "kinesym-probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def chromium_binary() -> str:
    """The headless browser: $KINESYM_CHROMIUM, else chromium / chromium-browser / google-chrome on PATH."""
    for name in (os.environ.get("KINESYM_CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)  # type: ignore[return-value]
    pytest.fail("no Chromium found: install the apt package 'chromium' (make system-deps) or set KINESYM_CHROMIUM")


def load_in_chromium(page: Path, tmp: Path) -> tuple[dict, list[str]]:
    """(probe record, Chromium console lines) for ``page`` loaded in headless Chromium."""
    probed = tmp / f"probed-{page.name}"
    probed.write_text(page.read_text(encoding="utf-8").replace("<head>", "<head>" + _PROBE, 1), encoding="utf-8")
    cmd = [chromium_binary(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           f"--user-data-dir={tmp / 'profile'}", "--enable-logging=stderr", "--v=0",
           "--virtual-time-budget=5000", "--window-size=1280,1024", "--dump-dom", probed.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    match = re.search(r'<pre id="kinesym-probe">(.*?)</pre>', proc.stdout, re.S)
    assert match, f"probe did not report (exit {proc.returncode}): {proc.stderr[-2000:]}"
    record = json.loads(match.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"))
    console_lines = [line for line in proc.stderr.splitlines() if ":CONSOLE" in line]
    return record, console_lines


def _figure(path: Path, seed: int, dpi: int = 60) -> Path:
    rng = np.random.default_rng(seed)
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=dpi)
    ax.plot(np.cumsum(rng.normal(size=(100, 3)), axis=0))
    ax.set_title(f"figure {seed}")
    fig.savefig(path)
    plt.close(fig)
    return path


def _gif(path: Path, n_frames: int = 8, size: tuple[int, int] = (80, 60), seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    frames = [Image.fromarray(rng.integers(0, 255, (size[1], size[0], 3), dtype=np.uint8)) for _ in range(n_frames)]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=100, loop=0)
    return path


HEADLINE = [
    ("success_rate (corrected)", 0.95, "object lifted >= 5 cm and held 1 s"),
    ("median_grasp_error_m", 0.0123456, "distance from grasp point to target"),
    ("n_trials", 20, "novel placements"),
]
TRIALS = [{"success": i % 3 != 0, "grasp_error_m": 0.01 * i, "pure_promp": {"success": i % 2 == 0}} for i in range(6)]


def test_report_loads_without_errors_and_every_figure_renders(tmp_path: Path) -> None:
    figures = [_figure(tmp_path / f"fig{i}.png", i) for i in range(3)]
    page = write_html_report(tmp_path, title="demo <run>", headline=HEADLINE, figures=figures, trials=TRIALS,
                             video=_gif(tmp_path / "run.gif"), extra={"config": {"seed": 0}})
    assert page == tmp_path / "index.html"
    record, console_lines = load_in_chromium(page, tmp_path)
    assert record["errors"] == []
    assert console_lines == []
    assert record["resources"] == []  # nothing fetched: everything is inline
    shown = [im for im in record["images"] if im["cls"] == "figure"]
    assert len(shown) == len(figures)
    for im in record["images"]:
        assert im["w"] > 0 and im["h"] > 0 and im["natural"] > 0, im
    assert [im["cls"] for im in record["images"]].count("video") == 1


def test_probe_catches_a_broken_page(tmp_path: Path) -> None:
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><head></head><body><img class="figure" src="data:image/png;base64,AAAA">'
                    '<script>console.error("boom"); undefinedFunction();</script></body></html>')
    record, console_lines = load_in_chromium(page, tmp_path)
    assert any("boom" in e for e in record["errors"])
    assert any("undefinedFunction" in e for e in record["errors"])
    assert any(e.startswith("resource IMG") for e in record["errors"])
    assert record["images"][0]["natural"] == 0
    assert console_lines  # Chromium's own log sees the console error as well


def test_page_is_self_contained_and_shows_numbers_definitions_and_trials(tmp_path: Path) -> None:
    page = write_html_report(tmp_path, title="t", headline=HEADLINE, figures=[_figure(tmp_path / "a.png", 1)],
                             trials=TRIALS)
    text = page.read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", text)
    assert "<link" not in text and "<script" not in text
    for name, _, definition in HEADLINE:
        assert html.escape(name) in text and html.escape(definition) in text
    assert "0.01235" in text  # 4 significant digits
    assert text.count("<tr>") == len(HEADLINE) + 1 + len(TRIALS) + 1  # header rows + one per row
    assert "pure_promp.success" in text  # nested dicts become dotted columns


def test_large_media_are_shrunk_under_5_mb_and_the_page_says_so(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    figures = []
    for i in range(4):  # incompressible noise: ~2.3 MB PNG each, ~9 MB together
        path = tmp_path / f"noise{i}.png"
        Image.fromarray(rng.integers(0, 255, (800, 1000, 3), dtype=np.uint8)).save(path)
        figures.append(path)
    assert sum(p.stat().st_size for p in figures) > 1.5 * MAX_PAGE_BYTES
    video = _gif(tmp_path / "big.gif", n_frames=16, size=(400, 300), seed=1)
    assert video.stat().st_size > 1_500_000
    page = write_html_report(tmp_path, title="big", headline=HEADLINE, figures=figures, trials=TRIALS, video=video)
    assert page.stat().st_size <= MAX_PAGE_BYTES
    text = page.read_text(encoding="utf-8")
    assert text.count("downscaled from 1000×800") == len(figures)
    assert "frames" in text and "to keep the page small" in text
    record, _ = load_in_chromium(page, tmp_path)
    assert record["errors"] == []
    assert all(im["natural"] > 0 for im in record["images"])


def test_missing_figure_is_listed_not_raised_and_bad_headline_raises(tmp_path: Path) -> None:
    page = write_html_report(tmp_path, title="t", headline=HEADLINE, figures=[tmp_path / "nope.png"], trials=[])
    assert "nope.png — left out" in page.read_text(encoding="utf-8")
    with pytest.raises(InvalidParameterError):
        write_html_report(tmp_path, title="t", headline=[("only two", 1)], figures=[], trials=[])  # type: ignore[list-item]
    with pytest.raises(InvalidParameterError):
        write_html_report(tmp_path, title="t", headline=HEADLINE, figures=[tmp_path / "x.bmp"], trials=[])


def test_mp4_over_budget_is_left_out_with_a_note(tmp_path: Path) -> None:
    video = tmp_path / "run.mp4"
    video.write_bytes(io.BytesIO(b"\0" * 1_600_000).getvalue())
    text = write_html_report(tmp_path, title="t", headline=HEADLINE, figures=[], trials=[], video=video).read_text()
    assert "left out: 1.6 MB" in text and "<video" not in text


def test_headline_from_reads_dotted_keys_and_definitions() -> None:
    from kinesym.report import headline_from

    report = {"success_rate": 0.5, "recognition": {"median_yaw": 1.5}, "model": None,
              "definitions": {"success": "lifted and held"}}
    rows = headline_from(report, [("success_rate", "success"), ("recognition.median_yaw", "yaw error"),
                                  ("model.kind", "x"), ("missing", "y")])
    assert rows == [("success_rate", 0.5, "lifted and held"), ("recognition.median_yaw", 1.5, "yaw error")]


def test_frames_to_gif_round_trip_and_bad_frames(tmp_path: Path) -> None:
    from kinesym.report import frames_to_gif

    rng = np.random.default_rng(3)
    frames = [rng.integers(0, 255, (120, 640, 3), dtype=np.uint8) for _ in range(5)]
    path = frames_to_gif(frames, tmp_path / "run.gif", fps=5)
    with Image.open(path) as img:
        assert img.n_frames == 5 and img.size == (480, 90) and img.info["duration"] == 200
    with pytest.raises(InvalidParameterError, match="no frames"):
        frames_to_gif([], tmp_path / "x.gif")
    with pytest.raises(InvalidParameterError, match="frame 1"):
        frames_to_gif([frames[0], frames[1][:, :10]], tmp_path / "x.gif")
