"""Consistency between the files of one directory (a model and the problem built from it).

Each file contributes *facts* (its domain, its writer, the names it defines); files of one
directory must agree on the facts they share, and names one file uses must be defined by
the file they come from. The first disagreement raises ``ModelFileError`` naming both
files and the field.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from kinesym.errors import KinesymError, ModelFileError


def check_agree(facts: Mapping[str, Mapping[str, Any]], keys: Iterable[str], *,
                error: type[KinesymError] = ModelFileError) -> None:
    """Files (name -> their facts) must give equal values for each of ``keys`` they both state.

    A fact that is None (not recorded, e.g. an older file without a writer) is skipped.
    """
    for key in keys:
        stated = [(name, f[key]) for name, f in facts.items() if f.get(key) is not None]
        for name, value in stated[1:]:
            first, want = stated[0]
            if value != want:
                raise error(f"{name}: field {key!r} is {value!r} but {first} has {want!r}; "
                            f"the files are not from the same run")


def check_subset(user: str, field: str, names: Iterable[Any], owner: str, defined: Iterable[Any], *,
                 error: type[KinesymError] = ModelFileError) -> None:
    """Every name in ``names`` (field ``field`` of ``user``) must be defined by ``owner``."""
    missing = sorted(set(names) - set(defined), key=str)
    if missing:
        raise error(f"{user}: field {field!r} uses {missing[:5]} which {owner} does not define; "
                    f"the files are not from the same model")
