"""Named kinds of one sort, looked up by the name a user typed: the one registry every task table uses.

``Registry("demo target", {"object": ObjectGraspTask, ...})`` is a read-only mapping from
names to whatever builds the kind (a class or a function). Looking up a name it does not
hold raises the registry's :class:`~kinesym.errors.KinesymError` subclass with a message that
names the choices (``unknown demo target 'car'; demo targets are object, human``), never a
bare ``KeyError``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Generic, TypeVar

from kinesym.errors import InvalidParameterError, KinesymError

T = TypeVar("T")


class Registry(Mapping[str, T], Generic[T]):
    """A read-only table of named kinds.

    Parameters
    ----------
    what : str
        What the names name, singular (``"demo target"``, ``"tabletop task"``), for messages.
    entries : mapping of str to T
        The kinds, in the order they are listed.
    error : type of KinesymError
        Raised for an unknown name (default :class:`~kinesym.errors.InvalidParameterError`).
    """

    def __init__(self, what: str, entries: Mapping[str, T], *,
                 error: type[KinesymError] = InvalidParameterError) -> None:
        self.what = what
        self.error = error
        self._entries = dict(entries)

    def __getitem__(self, name: str) -> T:
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise self.error(f"unknown {self.what} {name!r}; {self.what}s are {', '.join(self._entries)}") from None

    def __contains__(self, name: object) -> bool:
        try:
            return name in self._entries
        except TypeError:  # an unhashable name is no name of it
            return False

    def get(self, name: str, default: T | None = None) -> T | None:
        return self._entries.get(name, default)

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.what!r}, {list(self._entries)})"
