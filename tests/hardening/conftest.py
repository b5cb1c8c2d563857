"""Shared valid files for the hostile-input suite, and the count of hostile cases it ran."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from hardening_mutations import TALLY  # noqa: E402


@pytest.fixture(scope="session")
def valid_files(tmp_path_factory):
    from hardening_loaders import build_valid_files, loaders

    root = tmp_path_factory.mktemp("valid")
    made = build_valid_files(root)
    return root, made, loaders(root, made)


def pytest_terminal_summary(terminalreporter):
    if TALLY:
        passed = sum(ok for _, _, ok in TALLY)
        groups = sorted({name for name, _, _ in TALLY})
        counts = ", ".join(f"{g} {sum(n == g for n, _, _ in TALLY)}" for g in groups)
        terminalreporter.write_line(f"hardening: {len(TALLY)} hostile cases ({counts}), {passed} passed")
    from hardening_child import MEASURED

    if MEASURED:
        rss = max(MEASURED, key=lambda m: m[1])
        cpu = max(MEASURED, key=lambda m: m[2])
        terminalreporter.write_line(f"hardening: {len(MEASURED)} measured child cases; peak RSS {rss[1]:.0f} MB "
                                    f"({rss[0]}), max CPU {cpu[2]:.2f} s ({cpu[0]})")
