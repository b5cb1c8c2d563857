"""Mutation check of the key formulas: each mutant must make at least one test fail.

Each mutant replaces one expression in a *copy* of ``src/`` (the shared tree is never
touched) and runs the tests that guard it with that copy first on ``PYTHONPATH``. A mutant
is *killed* when pytest fails. Prints one JSON line; exit code 1 if any mutant survives.

    .venv/bin/python tests/hardening/mutants.py [--only NAME]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: name -> (file under src/kinesym, original text, mutated text, tests that must catch it); a mutant that
#: must change several places gives tuples of texts, replaced pairwise
MUTANTS = {
    "niw-nu0-denominator": (
        "promp/fit.py", "cov /= n_eff + prior_strength", "cov /= n_eff",
        ["tests/promp/test_promp_fit.py", "tests/hardening/test_formulas.py"]),
    "outcome-renormalisation": (
        "symbols/build.py", "Outcome(out.probability / total, out.add", "Outcome(out.probability, out.add",
        ["tests/symbols/test_ppddl_rounding.py", "tests/hardening/test_formulas.py"]),
    "friction-cone-half-angle": (
        "grasp/planner.py", "cos_cone = math.cos(math.atan(friction))", "cos_cone = math.cos(friction)",
        ["tests/grasp/test_grasp_planner.py", "tests/hardening/test_formulas.py"]),
    "friction-cone-one-contact": (  # both places that require both contacts: the prefilter and the exact test
        "grasp/planner.py", ("ok &= ok.T", "keep &= np.minimum(cos1, cos2) > cos_cone"),
        ("ok |= ok.T", "keep &= np.maximum(cos1, cos2) > cos_cone"),
        ["tests/grasp/test_grasp_planner.py", "tests/hardening/test_formulas.py"]),
    "phase-normalisation-offset": (
        "promp/phase.py", "z = (t - t[0]) / duration", "z = t / duration",
        ["tests/promp/test_promp_basis.py", "tests/promp/test_promp_fit.py", "tests/hardening/test_formulas.py"]),
    "phase-normalisation-scale": (
        "promp/phase.py", "z = (t - t[0]) / duration", "z = (t - t[0]) / t[-1]",
        ["tests/promp/test_promp_basis.py", "tests/promp/test_promp_fit.py", "tests/hardening/test_formulas.py"]),
}


def run(name: str, spec: tuple, work: Path) -> dict:
    rel, old, new, tests = spec
    src = work / "src"
    if src.exists():
        shutil.rmtree(src)
    shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__"))
    path = src / "kinesym" / rel
    text = path.read_text()
    olds, news = (old, new) if isinstance(old, tuple) else ((old,), (new,))
    for o, n in zip(olds, news, strict=True):
        if text.count(o) != 1:
            return {"mutant": name, "status": "not-applicable", "reason": f"{o!r} not found once in {rel}"}
        text = text.replace(o, n)
    path.write_text(text)
    env = {**os.environ, "PYTHONPATH": str(src), "PYTHONDONTWRITEBYTECODE": "1"}
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    failed = [line.split(" ")[1] for line in proc.stdout.splitlines() if line.startswith("FAILED")]
    return {"mutant": name, "status": "killed" if proc.returncode == 1 else
            ("survived" if proc.returncode == 0 else f"error-{proc.returncode}"),
            "failing_test": failed[:1], "seconds": round(time.perf_counter() - start, 1)}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--only", default=None)
    parser.add_argument("--existing", action="store_true", help="only the tests outside tests/hardening")
    args = parser.parse_args()
    if args.existing:
        for n, (rel, old, new, tests) in list(MUTANTS.items()):
            MUTANTS[n] = (rel, old, new, [t for t in tests if "hardening" not in t])
    with tempfile.TemporaryDirectory() as tmp:
        results = [run(n, s, Path(tmp)) for n, s in MUTANTS.items() if args.only in (None, n)]
    print(json.dumps({"mutants": results, "killed": sum(r["status"] == "killed" for r in results),
                      "total": len(results)}))
    return 0 if all(r["status"] == "killed" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
