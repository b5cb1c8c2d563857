"""Option domains for symbol learning: a registry of gymnasium-like option simulators.

>>> from kinesym.domains import make_domain
>>> env = make_domain("playroom")
>>> s = env.reset(seed=0)
>>> s_next, reward, done, info = env.step("move_hand_light")
"""

from __future__ import annotations

from typing import Any

from kinesym.domains.base import OptionDomain
from kinesym.domains.playroom import Playroom
from kinesym.domains.tabletop import Tabletop
from kinesym.domains.treasure import TreasureGame
from kinesym.errors import DomainError, InvalidParameterError
from kinesym.validate.params import check_keywords

#: Registry of domain names to their classes.
DOMAINS: dict[str, type[OptionDomain]] = {"playroom": Playroom, "tabletop": Tabletop, "treasure": TreasureGame}


def make_domain(name: str, **kwargs: Any) -> OptionDomain:
    """Build the option domain registered as ``name`` (``"playroom"``, ``"tabletop"``, ``"treasure"``).

    Raises
    ------
    DomainError
        If ``name`` is not registered.
    InvalidParameterError
        On a keyword the domain does not take, or a value of the wrong type.
    """
    if not isinstance(name, str):
        raise InvalidParameterError(f"make_domain: the domain name must be a string, got {type(name).__name__} "
                                    f"{name!r}"[:200])
    try:
        cls = DOMAINS[name]
    except KeyError:
        raise DomainError(f"unknown domain {name!r}; known domains: {', '.join(sorted(DOMAINS))}") from None
    return cls(**check_keywords(cls, kwargs, where=f"make_domain({name!r})"))


__all__ = ["DOMAINS", "OptionDomain", "Playroom", "Tabletop", "TreasureGame", "make_domain"]
