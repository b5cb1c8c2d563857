"""The layer contract: imports go one way (checked by import-linter), and the toy domains and
the symbol learner load without the physics engine."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import kinesym

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(kinesym.__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def _env(pythonpath: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(pythonpath)}


def test_toy_domains_and_symbols_import_without_pybullet():
    code = textwrap.dedent("""
        import sys
        sys.modules["pybullet"] = None  # any import of pybullet now raises ImportError
        import kinesym.domains.playroom, kinesym.domains.treasure, kinesym.symbols
        import kinesym.symbols.ppddl, kinesym.planning, kinesym.options
        from kinesym.domains import make_domain
        from kinesym.symbols import collect, learn_model
        data = collect(make_domain("treasure"), 60, seed=0)
        assert len(data) == 60 and data.domain == "treasure"
        assert not any(m.startswith("kinesym.sim") for m in sys.modules), sorted(sys.modules)
        print("ok")
    """)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(SRC), timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ok"


def test_the_layer_contract_holds():
    run = subprocess.run([str(LINT), "--config", str(ROOT / "pyproject.toml"), "--no-cache"], capture_output=True,
                         text=True, env=_env(SRC), cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "layers KEPT" in run.stdout


def test_an_upward_import_inside_a_function_breaks_a_layers_contract(tmp_path):
    # the same kind of contract on a two-layer package whose lower layer imports the upper one lazily
    pkg = tmp_path / "layered"
    (pkg / "low").mkdir(parents=True)
    (pkg / "high").mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "high" / "__init__.py").write_text("VALUE = 1\n")
    (pkg / "low" / "__init__.py").write_text("def f():\n    from layered.high import VALUE\n    return VALUE\n")
    config = tmp_path / "contract.toml"
    config.write_text(textwrap.dedent("""
        [tool.importlinter]
        root_package = "layered"

        [[tool.importlinter.contracts]]
        name = "layers"
        type = "layers"
        containers = ["layered"]
        exhaustive = true
        layers = ["high", "low"]
    """))
    run = subprocess.run([str(LINT), "--config", str(config), "--no-cache"], capture_output=True, text=True,
                         env=_env(tmp_path), cwd=tmp_path, timeout=300)
    assert run.returncode != 0
    assert "layered.low is not allowed to import layered.high" in run.stdout
