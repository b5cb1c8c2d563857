"""``index.html``: a self-contained page a person can look at beside ``report.json``.

The page has no scripts, no external style sheets and no network fetches: figures and the
video are ``data:`` URIs (:mod:`kinesym.report.embed`) and the style is one inline
``<style>``. The whole page is kept under :data:`MAX_PAGE_BYTES`: text first (the per-trial
table is cut at :data:`MAX_TABLE_ROWS` rows), then the video (at most :data:`VIDEO_BUDGET`),
then the figures share what is left; anything shrunk or left out is said on the page.
"""

from __future__ import annotations

import datetime as _dt
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from kinesym.errors import InvalidParameterError
from kinesym.io import atomic_write_text
from kinesym.report.embed import Embedded, embed

MAX_PAGE_BYTES = 5_000_000
VIDEO_BUDGET = 1_500_000
MAX_TABLE_ROWS = 500
MAX_EXTRA_CHARS = 100_000
_MARGIN = 20_000  # page skeleton, notes, rounding

_STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:2em auto;max-width:1200px;padding:0 1em;color:#222}
h1{font-size:1.6em;margin-bottom:.2em} h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ddd}
.meta{color:#666;font-size:.9em}
table{border-collapse:collapse;font-size:.85em} th,td{border:1px solid #ddd;padding:.25em .5em;text-align:left}
th{background:#f4f4f4;position:sticky;top:0} tr:nth-child(even) td{background:#fafafa}
td.num{text-align:right;font-variant-numeric:tabular-nums} td.ok{color:#17692f} td.bad{color:#a3161b}
.headline td:nth-child(2){font-weight:600;text-align:right;white-space:nowrap}
.headline td:nth-child(3){color:#555}
figure{margin:1em 0} figure img,video{max-width:100%;height:auto;border:1px solid #eee}
figcaption,.note{color:#666;font-size:.85em}
.scroll{overflow:auto;max-height:40em}
pre{background:#f7f7f7;padding:.6em;overflow:auto;max-height:30em;font-size:.8em}
"""


def format_value(value: Any) -> str:
    """A number or value as the page shows it: floats to 4 significant digits, None as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        text = "[" + ", ".join(format_value(v) for v in value[:8]) + (", …" if len(value) > 8 else "") + "]"
        return text
    if isinstance(value, Mapping):
        return json.dumps(value, default=str)[:200]
    return str(value)


def flatten(row: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts as dotted columns: ``{"pure_promp": {"success": True}}`` → ``{"pure_promp.success": True}``."""
    flat: dict[str, Any] = {}
    for key, value in row.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def _cell(value: Any) -> str:
    cls = ""
    if isinstance(value, bool):
        cls = ' class="ok"' if value else ' class="bad"'
    elif isinstance(value, int | float):
        cls = ' class="num"'
    return f"<td{cls}>{html.escape(format_value(value))}</td>"


def _headline_html(headline: Sequence[tuple[str, object, str]]) -> str:
    rows = []
    for item in headline:
        if len(item) != 3:
            raise InvalidParameterError(f"headline items are (name, value, definition), got {item!r}")
        name, value, definition = item
        rows.append(f"<tr><td>{html.escape(str(name))}</td><td>{html.escape(format_value(value))}</td>"
                    f"<td>{html.escape(str(definition))}</td></tr>")
    return ('<table class="headline"><tr><th>number</th><th>value</th><th>definition</th></tr>'
            + "".join(rows) + "</table>")


def _trials_html(trials: Sequence[Mapping[str, Any]]) -> str:
    if not trials:
        return '<p class="note">no trials</p>'
    flat = [flatten(t) for t in trials[:MAX_TABLE_ROWS]]
    columns: list[str] = []
    for row in flat:
        columns.extend(c for c in row if c not in columns)
    head = "<tr><th>#</th>" + "".join(f"<th>{html.escape(c)}</th>" for c in columns) + "</tr>"
    body = "".join(
        f'<tr><td class="num">{i}</td>' + "".join(_cell(row.get(c)) for c in columns) + "</tr>"
        for i, row in enumerate(flat)
    )
    note = ""
    if len(trials) > MAX_TABLE_ROWS:
        note = (f'<p class="note">showing the first {MAX_TABLE_ROWS} of {len(trials)} trials '
                "(all of them are in report.json)</p>")
    return f'{note}<div class="scroll"><table>{head}{body}</table></div>'


def _extra_html(extra: Mapping[str, Any] | None) -> str:
    if not extra:
        return ""
    text = json.dumps(extra, indent=2, default=str, allow_nan=True)
    note = ""
    if len(text) > MAX_EXTRA_CHARS:
        text = text[:MAX_EXTRA_CHARS]
        note = f'<p class="note">cut at {MAX_EXTRA_CHARS} characters (the full data is in report.json)</p>'
    return f"<h2>Details</h2>{note}<pre>{html.escape(text)}</pre>"


def _share(sizes: Sequence[int], total: int) -> list[int]:
    """Split ``total`` bytes over items of ``sizes`` (water-filling: small ones keep all they need)."""
    budgets = [0] * len(sizes)
    left, n_left = total, len(sizes)
    for i in sorted(range(len(sizes)), key=lambda k: sizes[k]):
        budgets[i] = min(sizes[i], left // max(n_left, 1))
        left -= budgets[i]
        n_left -= 1
    return budgets


def _figure_html(item: Embedded) -> str:
    caption = html.escape(item.name) + (f" — {html.escape(item.note)}" if item.note else "")
    if item.uri is None:
        return f'<figure><figcaption>{caption}</figcaption></figure>'
    w, h = item.size_px or (0, 0)
    return (f'<figure><img class="figure" src="{item.uri}" width="{w}" height="{h}" '
            f'alt="{html.escape(item.name)}"><figcaption>{caption}</figcaption></figure>')


def _video_html(item: Embedded | None) -> str:
    if item is None:
        return ""
    note = f'<p class="note">{html.escape(item.name)}{" — " + html.escape(item.note) if item.note else ""}</p>'
    if item.uri is None:
        return f"<h2>Video</h2>{note}"
    if item.mime.startswith("image/"):
        w, h = item.size_px or (0, 0)
        media = f'<img class="video" src="{item.uri}" width="{w}" height="{h}" alt="{html.escape(item.name)}">'
    else:
        media = f'<video class="video" controls muted loop playsinline src="{item.uri}"></video>'
    return f"<h2>Video</h2>{media}{note}"


def write_html_report(
    out_dir: str | os.PathLike[str],
    *,
    title: str,
    headline: list[tuple[str, object, str]],
    figures: list[Path],
    trials: list[dict],
    video: Path | None = None,
    extra: dict | None = None,
) -> Path:
    """Write ``out_dir/index.html``: headline numbers, figures, per-trial table, video.

    Parameters
    ----------
    out_dir : path
        Directory of the run (``report.json`` lives there); created if missing.
    title : str
        Page title and heading.
    headline : list of (name, value, definition)
        The numbers that matter, each with what it means (shown in a table).
    figures : list of Path
        PNG/JPEG/GIF files; each is inlined (downscaled if the page would exceed 5 MB).
        Missing or unreadable files are listed as left out, not raised.
    trials : list of dict
        One row per trial; nested dicts become dotted columns.
    video : Path, optional
        GIF, MP4 or WebM, inlined if it fits the video budget (GIFs are thinned to fit).
    extra : dict, optional
        Anything else, shown as pretty-printed JSON.

    Returns
    -------
    Path
        ``out_dir/index.html`` (at most :data:`MAX_PAGE_BYTES` bytes).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    text = (_headline_html(headline) + _trials_html(trials) + _extra_html(extra)).encode("utf-8")
    budget = MAX_PAGE_BYTES - _MARGIN - len(text)
    shown_video = None
    if video is not None:
        shown_video = embed(Path(video), min(VIDEO_BUDGET, budget // 2))
        budget -= shown_video.encoded_bytes
    paths = [Path(p) for p in figures]
    sizes = [4 * (p.stat().st_size + 2) // 3 if p.is_file() else 0 for p in paths]
    shown = [embed(p, b) for p, b in zip(paths, _share(sizes, budget), strict=True)]
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    page = (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width,initial-scale=1">'
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        f'<p class="meta">written {stamp}; the numbers and every trial are in report.json beside this page. '
        "Images are inlined (no network access needed); any that were shrunk to keep the page under "
        f"{MAX_PAGE_BYTES / 1e6:.0f} MB say so in their caption.</p>"
        f"<h2>Headline</h2>{_headline_html(headline)}"
        + (f"<h2>Figures</h2>{''.join(_figure_html(f) for f in shown)}" if shown else "")
        + _video_html(shown_video)
        + f"<h2>Trials ({len(trials)})</h2>{_trials_html(trials)}"
        + _extra_html(extra)
        + "</body></html>\n"
    )
    path = out / "index.html"
    atomic_write_text(path, page)
    return path


def headline_from(report: Mapping[str, Any], items: Sequence[tuple[str, str]]) -> list[tuple[str, object, str]]:
    """Headline rows ``(key, report[key], definition)`` of a run's ``report.json`` payload.

    ``items`` pairs each report key with its definition: a key of ``report["definitions"]`` if it
    is one, else the text itself. A dotted key (``"recognition.median_mask_yaw_error_deg"``)
    reads nested dicts. Keys missing from ``report`` (or under a None) are skipped.
    """
    definitions = report.get("definitions", {})
    rows = []
    for key, text in items:
        node: Any = report
        for part in key.split("."):
            node = node.get(part, _MISSING) if isinstance(node, Mapping) else _MISSING
        if node is not _MISSING:
            rows.append((key, node, str(definitions.get(text, text))))
    return rows


_MISSING = object()
