"""The registry of every option domain the CLI and the jobs know, by name.

The toy domains (:data:`kinesym.domains.DOMAINS`: ``playroom``, ``treasure``) and the
collaborative tabletop (:class:`kinesym.collab.Tabletop`). Symbol learning and planning
take domain objects; turning a name (a ``--domain`` flag, a data set's or a model's
recorded domain) into one happens here.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from kinesym.collab import Tabletop
from kinesym.domains import DOMAINS as TOY_DOMAINS
from kinesym.errors import DataSetError, KinesymError
from kinesym.options import OptionDomain, make_registered

#: Registry of domain names to their classes.
DOMAINS: dict[str, type[OptionDomain]] = {**TOY_DOMAINS, "tabletop": Tabletop}


def make_domain(name: str, **kwargs: Any) -> OptionDomain:
    """Build the option domain registered as ``name`` (``"playroom"``, ``"tabletop"``, ``"treasure"``).

    A tabletop built without ``skills_dir`` resolves the skill cache here, teaching it once if
    it is missing (:meth:`Tabletop.skills_dir`), so that its :meth:`~Tabletop.config` names the
    library every collection worker loads.

    Raises
    ------
    DomainError
        If ``name`` is not registered.
    InvalidParameterError
        On a keyword the domain does not take, or a value of the wrong type.
    """
    domain = make_registered(DOMAINS, name, kwargs)
    if isinstance(domain, Tabletop):
        domain.skills_dir()
    return domain


def dataset_domain(data: Any) -> OptionDomain:
    """The registered domain an option data set was collected in, rebuilt from its recorded config.

    Raises
    ------
    DataSetError
        An unknown domain name, or a recorded configuration that does not fit it.
    """
    if data.domain not in DOMAINS:
        raise DataSetError(f"data set is from unknown domain {data.domain!r}; "
                           f"known domains: {', '.join(sorted(DOMAINS))}")
    config = data.meta.get("config") or {}
    try:
        return make_domain(data.domain, **(config if isinstance(config, dict) else {}))
    except (TypeError, KinesymError) as exc:
        raise DataSetError(f"data set's domain configuration {config!r} does not fit {data.domain!r}: {exc}") from None


def load_option_data(path: str | os.PathLike[str]) -> tuple[Any, OptionDomain]:
    """An option data set from ``path`` and the registered domain it was collected in.

    :meth:`~kinesym.symbols.data.OptionDataset.load` reads a data set of any domain (symbols
    know no domain names); this checks the name and the recorded configuration too.

    Raises
    ------
    ModelFileError
        A file that is not a valid data set.
    DataSetError
        A data set of an unknown domain, or whose configuration does not fit it (the
        message names the file).
    """
    from kinesym.symbols.data import OptionDataset

    data = OptionDataset.load(path)
    try:
        return data, dataset_domain(data)
    except DataSetError as exc:
        raise DataSetError(f"{path}: {exc}") from None


def goal_grounder(domain: OptionDomain) -> Callable[[Any, Any], tuple[frozenset[str], str]] | None:
    """The domain's own goal grounding for :func:`~kinesym.symbols.ppddl.write_planning_files`'s
    ``ground``: the tabletop's per-conjunct :meth:`TaskGoal.ground`; None (ground from goal states)
    for the toy domains."""
    return domain.goal.ground if isinstance(domain, Tabletop) else None
