"""Figures of ``kinesym handover``: phase tracking, trajectories, fluency, one handover as a GIF."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.plots._common import new_figure, save_figure

MODE_LABELS = {"interaction_promp": "Interaction ProMP + phase estimation",
               "no_phase_estimation": "no phase estimation (nominal speed)",
               "wait_then_reach": "wait, then reach by IK"}


def plot_phase(results: Sequence[Any], path: str | os.PathLike[str], *, phase_from: float = 0.3) -> Path:
    """Estimated vs true phase over the observed fraction (left); median |error| per bin (right)."""
    fig, (ax, bx) = new_figure(1, 2, figsize=(10, 4))
    bins = np.linspace(0.0, 1.0, 11)
    for mode, color in (("interaction_promp", "tab:blue"), ("no_phase_estimation", "tab:orange")):
        tracks = [np.array(r.phase_track) for r in results if r.mode == mode and len(r.phase_track)]
        for k, tr in enumerate(tracks):
            ax.plot(tr[:, 0], tr[:, 1], color=color, alpha=0.25, lw=0.8,
                    label=MODE_LABELS[mode] if k == 0 else None)
        if tracks:
            allp = np.vstack(tracks)
            err = np.abs(allp[:, 1] - allp[:, 0])
            idx = np.digitize(allp[:, 0], bins) - 1
            med = [np.median(err[idx == b]) if np.any(idx == b) else np.nan for b in range(len(bins) - 1)]
            bx.plot(0.5 * (bins[1:] + bins[:-1]), med, "o-", color=color, label=MODE_LABELS[mode])
    ax.plot([0, 1], [0, 1], "k--", lw=1, label="truth")
    ax.set_xlabel("observed fraction of the hand's motion (true phase)")
    ax.set_ylabel("estimated phase")
    ax.legend(fontsize=7, loc="upper left")
    bx.axvline(phase_from, color="grey", ls=":", lw=1)
    bx.axhline(0.05, color="grey", ls="--", lw=1)
    bx.set_xlabel("observed fraction")
    bx.set_ylabel("median |phase error|")
    bx.legend(fontsize=7)
    fig.suptitle("phase estimation on the perceived glove (all trials)")
    save_figure(fig, path)
    return Path(path)


def plot_trajectories(examples: Sequence[tuple[str, Any, Any]], path: str | os.PathLike[str]) -> Path:
    """Perceived glove and robot grasp point (x, y, z over time) for one trial per direction.

    ``examples`` are ``(direction, EpisodeLog, fk)`` with ``fk(q) -> grasp point (3,)``.
    """
    fig, axes = new_figure(len(examples), 3, figsize=(12, 3.2 * len(examples)), squeeze=False)
    for row, (direction, log, fk) in zip(axes, examples, strict=True):
        t = np.array([f[0] for f in log.frames])
        glove = np.array([f[1] if f[1] is not None else [np.nan] * 3 for f in log.frames])
        grip = np.array([fk(f[2]) for f in log.frames])
        for k, (ax, name) in enumerate(zip(row, "xyz", strict=True)):
            ax.plot(t, glove[:, k], "o-", ms=3, color="tab:orange", label="human glove (perceived)")
            ax.plot(t, grip[:, k], "s-", ms=3, color="tab:red", label="robot grasp point")
            ax.axvline(log.motion.onset_s, color="grey", ls=":", lw=1)
            ax.axvline(log.motion.arrival_s, color="grey", ls="--", lw=1)
            if log.exchange_s is not None:
                ax.axvline(log.exchange_s, color="green", lw=1)
            ax.set_title(f"{direction}: {name} (m)", fontsize=9)
            ax.set_xlabel("time (s)")
        row[0].legend(fontsize=7)
    fig.suptitle("human and robot during a handover (dotted: onset, dashed: hand arrives, green: exchange)")
    save_figure(fig, path)
    return Path(path)


def plot_fluency(summary: dict[str, dict[str, Any]], path: str | os.PathLike[str], *,
                 paired: dict[str, Any] | None = None) -> Path:
    """Bars of mean human idle, robot idle and handover time per mode and direction.

    ``summary[direction][mode]`` is the mode's :class:`~kinesym.pipeline.handover_report.ModeSummary`
    (``human_idle_s``, ``robot_idle_s``, ``handover_s``, ``success_rate``). With
    ``paired[direction]`` (a :class:`~kinesym.pipeline.handover_report.PairedFluency`: per-mode means
    over the motions every mode handed over) the bars show those paired means. Both are read by
    attribute: figures sit below the jobs and import none of them.
    """
    metrics = ("human_idle_s", "robot_idle_s", "handover_s")
    fig, axes = new_figure(1, len(summary), figsize=(5.5 * len(summary), 4), squeeze=False)
    for ax, (direction, modes) in zip(axes[0], summary.items(), strict=True):
        names = [m for m in MODE_LABELS if m in modes]
        x = np.arange(len(metrics))
        w = 0.8 / max(len(names), 1)
        pair = paired.get(direction) if paired else None
        use_pair = pair is not None and pair.n_trials > 0
        for k, mode in enumerate(names):
            if use_pair:
                vals = [pair.means.get(mode, {}).get(m) or 0.0 for m in metrics]
            else:
                vals = [getattr(modes[mode], m) or 0.0 for m in metrics]
            rate = modes[mode].success_rate
            ax.bar(x + k * w, vals, w, label=f"{MODE_LABELS[mode]} ({100 * (rate or 0):.0f} % success)")
        ax.set_xticks(x + w * (len(names) - 1) / 2, ["human idle", "robot idle", "handover"])
        ax.set_ylabel("mean seconds")
        ax.set_title(f"{direction}: {pair.n_trials} motions every mode handed over" if use_pair else direction)
        ax.legend(fontsize=7)
    fig.suptitle("fluency (Hoffman 2019): lower is better")
    save_figure(fig, path)
    return Path(path)


def write_gif(images: Sequence[tuple[float, np.ndarray]], path: str | os.PathLike[str], *, fps: float = 15.0) -> Path:
    """An animated GIF of chest-camera frames ``(t, rgb)`` (Pillow), written atomically."""
    from PIL import Image

    from kinesym.io import atomic_path

    frames = [Image.fromarray(np.asarray(rgb, dtype=np.uint8)) for _, rgb in images]
    if not frames:
        raise ValueError("write_gif: no frames")
    with atomic_path(path) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    return Path(path)
