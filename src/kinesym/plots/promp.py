"""ProMP figure: demonstrations, prior mean ± 2σ band and conditioned mean ± 2σ, one panel per DOF.

Used by ``kinesym promp condition --plot`` and by the demo's ``demos.png``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinesym.plots._common import new_figure, save_figure
from kinesym.promp.model import ProMP
from kinesym.promp.validate import check_dims, check_trajectories


def plot_promp(
    model: ProMP,
    trajectories: Sequence[Any] | None = None,
    conditioned: ProMP | None = None,
    path: str | os.PathLike[str] = "promp.png",
    *,
    dim_names: Sequence[str] | None = None,
    dims: Sequence[int | str] | None = None,
    n_phases: int = 200,
    observations: dict[int, tuple[np.ndarray, np.ndarray]] | None = None,
    title: str | None = None,
) -> None:
    """Save a per-DOF figure of a ProMP.

    Parameters
    ----------
    model : ProMP
        The prior (fitted model); drawn as its mean and ±2σ predictive band (grey).
    trajectories : sequence of (T_i, D) arrays or Demonstration, optional
        Demonstrations, drawn against their phase (thin lines).
    conditioned : ProMP, optional
        A posterior from :meth:`ProMP.condition`; drawn as mean and ±2σ band (blue).
    path : path-like
        Output image (format from the suffix), written atomically.
    dim_names : sequence of str, optional
        Panel titles; default ``model.dim_names_``.
    dims : sequence of int or str, optional
        DOFs to draw (default all).
    n_phases : int
        Phase samples per curve.
    observations : dict of int to (phases (n,), values (n,)), optional
        Conditioning points to mark per DOF.
    title : str, optional
    """
    names = tuple(dim_names) if dim_names is not None else model.dim_names_
    idx = np.arange(model.n_dims_) if dims is None else check_dims(dims, model.dim_names_)
    z = np.linspace(0.0, 1.0, n_phases)
    demos = check_trajectories(trajectories)[0] if trajectories is not None else []
    n_cols = min(4, idx.shape[0])
    n_rows = math.ceil(idx.shape[0] / n_cols)
    fig, axes = new_figure(n_rows, n_cols, figsize=(3.2 * n_cols, 2.3 * n_rows), squeeze=False, sharex=True)
    bands = [(model, "0.45", "prior ±2σ")]
    if conditioned is not None:
        bands.append((conditioned, "tab:blue", "conditioned ±2σ"))
    curves = [(m.mean_trajectory(z), m.std_trajectory(z), c, label) for m, c, label in bands]
    for panel, d in enumerate(idx):
        ax = axes[panel // n_cols][panel % n_cols]
        for i, demo in enumerate(demos):
            ax.plot(np.linspace(0, 1, demo.shape[0]), demo[:, d], color="tab:orange", lw=0.6, alpha=0.5,
                    label="demonstrations" if i == 0 else None)
        for mean, std, color, label in curves:
            ax.fill_between(z, mean[:, d] - 2 * std[:, d], mean[:, d] + 2 * std[:, d], color=color, alpha=0.2,
                            lw=0, label=label)
            ax.plot(z, mean[:, d], color=color, lw=1.4)
        if observations and int(d) in observations:
            oz, ov = observations[int(d)]
            ax.plot(oz, ov, "k.", ms=5, label="observed")
        ax.set_title(names[d] if d < len(names) else f"dim {d}", fontsize=9)
        ax.tick_params(labelsize=7)
    for panel in range(idx.shape[0], n_rows * n_cols):
        axes[panel // n_cols][panel % n_cols].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("phase z", fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1.0 + 0.02 / n_rows))
    if title:
        fig.suptitle(title, y=1.0 + 0.08 / n_rows, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
