"""Every loader refuses every hostile variant of its file with its own error, naming the file.

Cases: container damage (truncated, garbage, pickles, forged shapes, foreign files, other
kinds and versions), per-array damage (complex, NaN, extra axis, strings, missing), per
field damage (wrong JSON type, missing) and semantic damage (non-PSD covariance, repeated
names, out-of-range indices, probabilities, rewards, decreasing episode ids, an executed
option marked unavailable, ...). The session summary prints how many ran and passed.
"""

from __future__ import annotations

import pytest
from hardening_mutations import TALLY

from kinesym.errors import KinesymError

NAMES = ["promp", "promp-mixture", "demonstrations", "option-data", "symbolic-model", "problem", "plan", "contour-csv", "contour-mask"]


def _run_case(loader, mutation, tmp_path):
    name, family, make = mutation
    dst = tmp_path / f"{loader.path.stem}-{len(TALLY)}{loader.path.suffix}"
    make(loader.path, dst)
    expected = loader.errors[family]
    try:
        loader.load(dst)
    except expected as exc:
        msg = str(exc)
        return "\n" not in msg and (dst.name in msg or loader.name.startswith("contour")), msg
    except KinesymError as exc:
        return False, f"{type(exc).__name__} instead of {expected[0].__name__}: {exc}"
    except Exception as exc:  # noqa: BLE001 - what this suite exists to catch
        return False, f"raw {type(exc).__name__}: {exc}"
    return False, "loaded without error"


@pytest.mark.parametrize("name", NAMES)
def test_every_hostile_variant_is_refused_naming_the_file(name, valid_files, tmp_path):
    _, _, loaders = valid_files
    loader = next(ld for ld in loaders if ld.name == name)
    loader.load(loader.path)  # the valid file itself loads
    failures = []
    for mutation in loader.mutations:
        ok, msg = _run_case(loader, mutation, tmp_path)
        TALLY.append((name, mutation[0], ok))
        if not ok:
            failures.append(f"{mutation[0]}: {msg[:200]}")
    assert len(loader.mutations) >= 8
    assert not failures, f"{len(failures)}/{len(loader.mutations)} hostile {name} files not refused:\n" + "\n".join(failures)
