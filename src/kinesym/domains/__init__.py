"""The toy option domains for symbol learning: Playroom and the Treasure Game.

Both are pure-Python simulators behind the :class:`~kinesym.options.OptionDomain` protocol
(no physics engine). The collaborative tabletop lives a layer higher, in
:mod:`kinesym.collab`; the registry of every domain the CLI knows is
:mod:`kinesym.pipeline.domains`.

>>> from kinesym.domains import make_domain
>>> env = make_domain("playroom")
>>> s = env.reset(seed=0)
>>> s_next, reward, done, info = env.step("move_hand_light")
"""

from __future__ import annotations

from typing import Any

from kinesym.domains.playroom import Playroom
from kinesym.domains.treasure import TreasureGame
from kinesym.options import OptionDomain, make_registered

#: Registry of the toy domains' names to their classes.
DOMAINS: dict[str, type[OptionDomain]] = {"playroom": Playroom, "treasure": TreasureGame}


def make_domain(name: str, **kwargs: Any) -> OptionDomain:
    """Build the toy domain registered as ``name`` (``"playroom"``, ``"treasure"``).

    Raises
    ------
    DomainError
        If ``name`` is not registered.
    InvalidParameterError
        On a keyword the domain does not take, or a value of the wrong type.
    """
    return make_registered(DOMAINS, name, kwargs)


__all__ = ["DOMAINS", "OptionDomain", "Playroom", "TreasureGame", "make_domain"]
