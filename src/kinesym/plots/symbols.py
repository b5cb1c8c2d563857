"""Figures of a learned symbolic model: effect clusters, symbol densities, factor table."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kinesym.plots._common import new_figure, save_figure

MAX_PANELS = 12


def plot_effect_clusters(model, data, path: str | os.PathLike[str]) -> None:
    """Per option, the effects ``s'`` of its partitions on the first two mask variables."""
    options = sorted({p["option"] for p in model.partitions})[:MAX_PANELS]
    cols = 4
    rows = max(1, -(-len(options) // cols))
    fig, axes = new_figure(rows, cols, figsize=(3.2 * cols, 2.8 * rows), squeeze=False)
    masks = np.abs(data.s_next - data.s) > 1e-9
    for ax, name in zip(axes.ravel(), options, strict=False):
        o = data.options.index(name)
        for k, p in enumerate(q for q in model.partitions if q["option"] == name):
            mask = p["mask"]
            rows_p = np.flatnonzero((data.option == o) & (masks == np.isin(np.arange(masks.shape[1]), mask)).all(1))
            X = data.s_next[np.ix_(rows_p[:300], mask[:2])]
            y = X[:, 1] if X.shape[1] > 1 else np.full(len(X), k, float)
            ax.scatter(X[:, 0], y, s=4, label=f"g{p['group']}")
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(options):]:
        ax.axis("off")
    save_figure(fig, path)


def plot_symbol_densities(model, path: str | os.PathLike[str]) -> None:
    """For one-variable factors, each symbol's density over its variable."""
    factors = [f for f, vs in enumerate(model.factors) if len(vs) == 1][:MAX_PANELS]
    cols = 3
    rows = max(1, -(-len(factors) // cols))
    fig, axes = new_figure(rows, cols, figsize=(4 * cols, 2.6 * rows), squeeze=False)
    for ax, f in zip(axes.ravel(), factors, strict=False):
        v = model.factors[f][0]
        for sym in model.factor_symbols(f):
            if sym.density is None:
                continue
            lo, hi = sym.examples[:, 0].min(), sym.examples[:, 0].max()
            pad = 3 * sym.density.bandwidth * sym.density.scale[0]
            x = np.linspace(lo - pad, hi + pad, 200)
            ax.plot(x, np.exp(sym.density.logpdf(x[:, None])), lw=1)
        ax.set_title(model.state_names[v], fontsize=8)
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(factors):]:
        ax.axis("off")
    save_figure(fig, path)


def plot_factor_table(model, path: str | os.PathLike[str]) -> None:
    """The factor x symbol table: which symbols each factor has, and their variables."""
    n_f = len(model.factors)
    width = max((len(model.factor_symbols(f)) for f in range(n_f)), default=1)
    grid = np.full((max(n_f, 1), max(width, 1)), np.nan)  # an empty model still draws a cell
    for f in range(n_f):
        for k, sym in enumerate(model.factor_symbols(f)):
            grid[f, k] = len(sym.partitions)
    fig, ax = new_figure(figsize=(min(2 + 0.5 * width, 14), 1 + 0.45 * n_f))
    ax.imshow(grid, cmap="viridis", aspect="auto")
    ax.set_yticks(range(n_f), [", ".join(model.state_names[v] for v in fs)[:40] for fs in model.factors], fontsize=7)
    ax.set_xlabel("symbol (colour: number of partitions it comes from)")
    save_figure(fig, path)


def plot_model(model, data, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
    """Write the three figures to ``out_dir``; returns name -> path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"effects": out / "effect_clusters.png", "densities": out / "symbol_densities.png",
             "factors": out / "factor_table.png"}
    plot_effect_clusters(model, data, files["effects"])
    plot_symbol_densities(model, files["densities"])
    plot_factor_table(model, files["factors"])
    return files
