"""Figure creation and atomic saving, headless (Agg)."""

from __future__ import annotations

import os
from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from kinesym.io import atomic_path  # noqa: E402


def new_figure(*args: Any, **kwargs: Any) -> tuple[Figure, Any]:
    """``plt.subplots`` on the Agg backend; close the figure with :func:`save_figure`."""
    return plt.subplots(*args, **kwargs)


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 120) -> None:
    """Save ``fig`` to ``path`` atomically (format from the suffix) and close it.

    Raises OutputError for an unwritable place or an extension the writer does not support.
    """
    from kinesym.validate import check_output

    try:
        check_output(path, option="figure", kind="figure")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
