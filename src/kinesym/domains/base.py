"""The option-domain protocol, re-exported from :mod:`kinesym.options` (where it lives)."""

from kinesym.options import OptionDomain, StepResult, episode_rng

__all__ = ["OptionDomain", "StepResult", "episode_rng"]
