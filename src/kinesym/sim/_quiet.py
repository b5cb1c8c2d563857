"""Silencing C-level writes of PyBullet to a standard stream (:func:`kinesym.quiet.quiet_fd`)."""

from kinesym.quiet import quiet_fd

__all__ = ["quiet_fd"]
