"""matplotlib figures, one module per stage (``plots.promp``, ``plots.grasp``, ...).

Figures are written with :func:`save_figure`, which uses the non-interactive Agg backend
and writes atomically.
"""

from kinesym.plots._common import new_figure, save_figure

__all__ = ["new_figure", "save_figure"]
