"""Validation: every file kinesym reads, every output it writes, every size it allocates.

Loaders never pick values out of a file by hand; they declare a schema and go through it,
so a file that is a kinesym file by its header but wrong inside (a string where a count
belongs, an index past the end, a covariance that is not PSD, a complex array, a NaN
reward) raises ``ModelFileError`` (``DataSetError`` for data sets) as
``"<file>: field '<name>': <reason>"`` before anything uses it.

Declaring a schema for a new ``.npz`` loader
--------------------------------------------
::

    from kinesym.validate import Array, Int, ListOf, Real, Schema, Str, Struct

    SKILL_SCHEMA = Schema(
        kind="skill",                      # the kind passed to kinesym.io.save_npz
        versions=(1,),
        meta=Struct({                      # JSON metadata, checked first
            "name": Str(nonempty=True),
            "dim_names": ListOf(Str(), unique=True, min_len=1, bind="D"),  # binds D = len
            "n_basis": Int(ge=1, le=LIMITS.max_basis, bind="K"),           # binds K = value
            "gain": Real(gt=0),
        }),
        arrays={                           # checked in order; plain symbols bind on first sight
            "mean": Array("real", shape=("D*K",)),
            "cov": Array("real", shape=("D*K", "D*K"), symmetric_psd=True),
            "labels": Array("integer", shape=("N",), index_of="D"),
        },
        checks=[my_cross_field_check],     # fn(arrays, meta, ctx); call ctx.fail(field, why)
    )

    arrays, meta, ctx = SKILL_SCHEMA.load(path)   # container + meaning; ctx.symbols["N"] ...

and write with ``kinesym.io.save_npz(path, "skill", arrays, meta)``. For JSON documents use
:class:`JsonSchema` (``JsonSchema(kind, doc=Struct({...}))``; ``.load(path)``). Field specs
(:mod:`kinesym.validate.fields`): ``Int``, ``Real``, ``Str`` (``choices``, ``pattern``,
``member_of`` a set bound by ``ListOf(..., bind_set=...)``), ``Bool``, ``ListOf``
(``unique``, ``length``, ``bind``), ``MapOf``, ``Struct`` (``Opt(...)`` fields may be
absent), ``Opt``, ``Anything``, and ``Array`` (dtype real/float/integer/bool/flag, shape
expressions ``"N"``, ``"D*K"``, ``"N+1"``, bounds, ``index_of``, ``unique``,
``non_decreasing``, ``increasing``, ``symmetric_psd``). To add a hostile-file test for a
new loader, register it in ``tests/hardening/hardening_loaders.py``.

Other checks
------------
- Outputs: :func:`check_output` (``--out``/``--plot``/``--save-plan``; the CLI runs
  :func:`check_cli_outputs` on every command before it starts), directories written as a
  unit with :func:`kinesym.io.atomic_directory`.
- Sizes: :data:`LIMITS`, :func:`check_count`, :func:`check_allocation`.
- API arguments: :func:`check_options` (a dict of options), :func:`check_keywords` (``**kwargs``
  forwarded to a constructor), :func:`as_real_array`, :func:`check_rigid_transform`.
- One directory's files agreeing: :func:`check_agree`, :func:`check_subset`.
"""

from kinesym.validate.directory import check_agree, check_subset
from kinesym.validate.fields import (
    Anything,
    Array,
    Bool,
    Int,
    ListOf,
    MapOf,
    Opt,
    Real,
    Str,
    Struct,
    check_symmetric_psd,
)
from kinesym.validate.limits import LIMITS, Limits, check_allocation, check_count
from kinesym.validate.outputs import FIGURE_SUFFIXES, check_cli_outputs, check_output
from kinesym.validate.params import (
    as_real_array,
    check_keywords,
    check_options,
    check_rigid_transform,
)
from kinesym.validate.schema import Context, JsonSchema, Schema

__all__ = [
    "FIGURE_SUFFIXES", "LIMITS", "Anything", "Array", "Bool", "Context", "Int", "JsonSchema",
    "Limits", "ListOf", "MapOf", "Opt", "Real", "Schema", "Str", "Struct", "as_real_array",
    "check_agree", "check_allocation", "check_cli_outputs", "check_count", "check_keywords", "check_options",
    "check_output", "check_rigid_transform", "check_subset", "check_symmetric_psd",
]
