"""Human-readable run reports: a self-contained ``index.html`` beside ``report.json``."""

from kinesym.report.html import MAX_PAGE_BYTES, headline_from, write_html_report
from kinesym.report.video import frames_to_gif

__all__ = ["MAX_PAGE_BYTES", "frames_to_gif", "headline_from", "write_html_report"]
