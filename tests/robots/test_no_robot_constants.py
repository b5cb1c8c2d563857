"""Every robot fact comes from a robot spec: no Baxter constant in the code outside the spec files.

The scan reads the *code* of every module under ``src/kinesym`` (comments and docstrings are
prose; they may speak of Baxter) and looks for names and literals that are Baxter's: its joint
and link names, its spec's numbers, and the module constants that used to copy them. Only the
spec files may hold them: the concrete specs ``kinesym/robots/baxter.py`` and ``panda.py`` (the
Panda's camera stand is Baxter's chest mount, stated in its own spec), ``kinesym/robots/__init__.py``
(the registry of specs by name, with the default robot's name) and ``kinesym/sim/robot_spec.py``
(re-exports the specs). ``kinesym/promp/synthetic_table.py`` is a synthetic arm of its own (its
links and shoulder are made up; no simulator runs) over a table region of the same size.
"""

from __future__ import annotations

import io
import re
import tokenize
from pathlib import Path

import pytest

import kinesym

SRC = Path(kinesym.__file__).parent
SPEC_FILES = {"robots/baxter.py", "robots/panda.py", "robots/__init__.py", "sim/robot_spec.py"}
NOT_A_ROBOT = {"promp/synthetic_table.py"}

#: Names of Baxter constants (module attributes that held Baxter's values) and Baxter-only API.
NAMES = {"BAXTER", "READY_POSITION", "READY_YAW", "ROBOT_DIMS", "CHEST_EYE", "CHEST_TARGET", "MAX_GRASP_WIDTH_M",
         "REACH_X", "REACH_Y", "baxter_urdf", "Baxter", "JOINT_NAMES"}
#: String literals naming Baxter's joints, links or the robot itself.
STRINGS = {"right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2", "right_gripper",
           "r_gripper_l_finger_joint", "r_gripper_r_finger_joint", "r_gripper_l_finger", "r_gripper_r_finger",
           "r_gripper_l_finger_tip", "r_gripper_r_finger_tip", "right_", "r_", "baxter"}
#: Baxter's numbers and the 7-joint layouts, as they appear in code (tokens joined by single spaces).
PATTERNS = [
    r"\b0\.020833\b", r"\b0\.0208\b",                       # URDF finger travel
    r"\b0\.064\d*\s*,\s*-\s*0\.259",                         # shoulder x, y
    r"\b0\.30\s*,\s*-\s*0\.80\s*,\s*0\.25\b",                # ready position
    r"\b0\.15\s*,\s*-\s*0\.05\s*,\s*0\.62\b",                # chest camera eye
    r"\b0\.68\s*,\s*-\s*0\.30\s*,\s*-\s*0\.20\b",            # chest camera target
    r"\b0\.45\s*,\s*0\.7[05]\s*\)\s*,\s*\(\s*-\s*0\.65\s*,\s*0\.10\b",  # reach box
    r"range\s*\(\s*3\s*,\s*10\s*\)",                       # 7 joints after the glove's 3 dims
    r"\bc\s*\+\s*7\b", r"\bc\s*\+\s*8\b", r"\b9\s*\+\s*7\b",  # context + 7 joints (+ gripper)
    r"\[\s*:\s*,\s*9\s*:\s*16\s*\]", r"\[\s*:\s*,\s*3\s*:\s*10\s*\]",
]


LAYOUT = (tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENCODING, tokenize.ENDMARKER)


def code_tokens(path: Path) -> list[tokenize.TokenInfo]:
    """The tokens of a module without comments and docstrings (a string that starts a statement)."""
    out, starts_statement = [], True
    for tok in tokenize.generate_tokens(io.StringIO(path.read_text(encoding="utf-8")).readline):
        if tok.type == tokenize.COMMENT:
            continue
        if tok.type in LAYOUT:
            starts_statement = starts_statement or tok.type in (tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT)
            continue
        if not (tok.type == tokenize.STRING and starts_statement):
            out.append(tok)
        starts_statement = False
    return out


def findings(path: Path) -> list[str]:
    """``"line N: what"`` for every Baxter name, string or number in the code of ``path``."""
    found = []
    toks = code_tokens(path)
    for tok in toks:
        if tok.type == tokenize.NAME and tok.string in NAMES:
            found.append(f"line {tok.start[0]}: name {tok.string}")
        elif tok.type == tokenize.STRING:
            body = re.sub(r"^[a-zA-Z]*('|\")|('|\")$", "", tok.string)
            if body in STRINGS or body.lower() == "baxter":
                found.append(f"line {tok.start[0]}: string {tok.string}")
    # the code without strings, tokens joined by spaces, so numbers are found across line breaks
    code = [t for t in toks if t.type != tokenize.STRING]
    flat, where = "", []
    for t in code:
        where.append((len(flat), t.start[0]))
        flat += t.string + " "
    for pattern in PATTERNS:
        for m in re.finditer(pattern, flat):
            line = max(n for offset, n in where if offset <= m.start())
            found.append(f"line {line}: {m.group(0)!r}")
    return found


def modules() -> list[Path]:
    return sorted(p for p in SRC.rglob("*.py") if p.relative_to(SRC).as_posix() not in SPEC_FILES | NOT_A_ROBOT)


def test_no_baxter_constant_outside_the_spec_files():
    bad = {p.relative_to(SRC).as_posix(): f for p in modules() if (f := findings(p))}
    assert not bad, "Baxter constants outside the robot spec files:\n" + "\n".join(
        f"  {m}: {item}" for m, items in bad.items() for item in items)


@pytest.mark.parametrize("snippet", [
    "from kinesym.sim.world import READY_POSITION\n",
    "X = BAXTER.ready_position\n",
    "joints = ('right_s0', 'right_s1')\n",
    "q = mean[:, list(range(3, 10))]\n",
    "SHOULDER = (0.064, -0.259)\n",
    "EYE = (0.15, -0.05,\n       0.62)\n",
    "y[:, c:c + 7]\n",
    "robot = 'baxter'\n",
])
def test_the_scan_catches_each_kind_of_constant(tmp_path, snippet):
    path = tmp_path / "module.py"
    path.write_text('"""A docstring may say Baxter, right_s0 and 0.020833."""\n' + snippet, encoding="utf-8")
    assert findings(path)


def test_prose_is_not_code(tmp_path):
    path = tmp_path / "module.py"
    path.write_text('"""Baxter\'s right_s0 at (0.064, -0.259)."""\n\n# READY_POSITION was (0.30, -0.80, 0.25)\n'
                    "def f():\n    '''Baxter: q = y[:, c:c + 7].'''\n    return 1\n", encoding="utf-8")
    assert findings(path) == []


def test_the_spec_files_hold_the_baxter_facts():
    assert findings(SRC / "robots" / "baxter.py")  # the scan would find them there: they are Baxter's
