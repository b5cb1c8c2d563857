"""Human-readable run reports: a self-contained ``index.html`` beside ``report.json``."""

from kinesym.report.html import MAX_PAGE_BYTES, headline_from, write_html_report

__all__ = ["MAX_PAGE_BYTES", "headline_from", "write_html_report"]
