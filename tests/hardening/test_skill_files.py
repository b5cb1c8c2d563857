"""Skill libraries that know their own files: a swapped, shared, foreign or mislabelled skill file
is refused on load with one ModelFileError naming the file and the field.

The library is built from real ProMP fits on small synthetic trajectories over each skill's
``[context, 7 joints, gripper]`` (no physics: the files are what is tested, not the motions).
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from hardening_mutations import TALLY

from kinesym.errors import InvalidParameterError, ModelFileError
from kinesym.promp import ProMP, ProMPMixture
from kinesym.robots import get_robot_spec
from kinesym.skills import SkillLibrary
from kinesym.skills.kinds import KINDS
from kinesym.skills.skill import Skill


def _model(name: str, seed: int, mixture: bool = False):
    rng = np.random.default_rng(seed)
    dims = (*KINDS[name].context_names, *get_robot_spec("baxter").joint_names, "gripper")
    t = np.linspace(0.0, 2.0, 25)
    demos = [np.sin(t[:, None] + rng.normal(size=len(dims))) + 0.01 * rng.normal(size=(t.size, len(dims)))
             for _ in range(5)]
    if mixture:
        return ProMPMixture(2, 4, dim_names=dims, seed=0).fit(demos, times=[t] * 5)
    return ProMP(4, dim_names=dims).fit(demos, times=[t] * 5)


@pytest.fixture(scope="module")
def library_dir(tmp_path_factory):
    lib = SkillLibrary({n: Skill(n, _model(n, i)) for i, n in enumerate(("pick", "place", "give", "take"))},
                       meta={"seed": 0})
    return lib.save(tmp_path_factory.mktemp("skills") / "lib")


def _index(d):
    return json.loads((d / "skills.json").read_text())


def _write_index(d, doc):
    (d / "skills.json").write_text(json.dumps(doc))


def _swap(d):
    a, b = (d / "pick.npz").read_bytes(), (d / "take.npz").read_bytes()
    (d / "pick.npz").write_bytes(b)
    (d / "take.npz").write_bytes(a)


def _second_entry(d):
    doc = _index(d)
    next(e for e in doc["skills"] if e["name"] == "take")["name"] = "pick"  # a second pick, on take.npz
    _write_index(d, doc)


def _shared_file(d):  # pick's entry points at take's file, with take's digest
    doc = _index(d)
    take = next(e for e in doc["skills"] if e["name"] == "take")
    pick = next(e for e in doc["skills"] if e["name"] == "pick")
    pick.update(file=take["file"], sha256=take["sha256"])
    _write_index(d, doc)


def _swap_with_digests(d):  # files swapped and the digests too: the labels still tell
    _swap(d)
    doc = _index(d)
    by = {e["name"]: e for e in doc["skills"]}
    by["pick"]["sha256"], by["take"]["sha256"] = by["take"]["sha256"], by["pick"]["sha256"]
    _write_index(d, doc)


def _promp_fit_model(d):  # an unlabelled `promp fit` model with place's dims, digest fixed up
    import hashlib

    _model("place", 9).save(d / "place.npz")
    doc = _index(d)
    next(e for e in doc["skills"] if e["name"] == "place")["sha256"] = hashlib.sha256(
        (d / "place.npz").read_bytes()).hexdigest()
    _write_index(d, doc)


def _model_lie(d):
    doc = _index(d)
    doc["skills"][0]["model"] = "ProMPMixture"
    _write_index(d, doc)


def _meta(value):
    def edit(d):
        doc = _index(d)
        doc["meta"] = value
        _write_index(d, doc)
    return edit


def _name_as_list(d):
    doc = _index(d)
    doc["skills"][0]["name"] = ["pick"]
    _write_index(d, doc)


def _entry_as_string(d):
    doc = _index(d)
    doc["skills"][1] = "place"
    _write_index(d, doc)


def _no_digest(d):
    doc = _index(d)
    del doc["skills"][2]["sha256"]
    _write_index(d, doc)


def _header_claims_8_tib(d):  # pick.npz's weight_mean claims 2^40 float64s; the digest is fixed up
    import hashlib
    import io
    import zipfile

    src = (d / "pick.npz").read_bytes()
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(src)) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "weight_mean.npy":
                head = io.BytesIO()
                np.lib.format.write_array_header_1_0(head, {"descr": "<f8", "fortran_order": False,
                                                            "shape": (1 << 40,)})
                data = head.getvalue() + b"\0" * 64
            zout.writestr(info.filename, data)
    (d / "pick.npz").write_bytes(out.getvalue())
    doc = _index(d)
    next(e for e in doc["skills"] if e["name"] == "pick")["sha256"] = hashlib.sha256(out.getvalue()).hexdigest()
    _write_index(d, doc)


CASES = {
    "header-claims-8-TiB": (_header_claims_8_tib, "weight_mean"),
    "swapped-files": (_swap, "sha256"),
    "swapped-files-and-digests": (_swap_with_digests, "label.skill"),
    "second-entry-same-name": (_second_entry, "listed twice"),
    "entry-points-at-another-file": (_shared_file, "file"),
    "promp-fit-model-in-place": (_promp_fit_model, "label"),
    "model-field-lies": (_model_lie, "model"),
    "meta-is-a-list": (_meta([1, 2]), "meta"),
    "meta-is-a-string": (_meta("seed 0"), "meta"),
    "name-is-a-list": (_name_as_list, "name"),
    "entry-is-a-string": (_entry_as_string, "skills[1]"),
    "no-digest": (_no_digest, "sha256"),
}


def test_the_library_round_trips(library_dir):
    lib = SkillLibrary.load(library_dir)
    assert lib.names == ("pick", "place", "give", "take")
    doc = _index(library_dir)
    assert all(len(e["sha256"]) == 64 for e in doc["skills"])


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_skill_file_that_is_not_what_the_library_says_is_refused(case, library_dir, tmp_path):
    edit, field = CASES[case]
    d = tmp_path / "lib"
    shutil.copytree(library_dir, d)
    edit(d)
    with pytest.raises(ModelFileError) as info:
        SkillLibrary.load(d)
    msg = str(info.value)
    ok = field in msg and "\n" not in msg and str(d) in msg
    TALLY.append(("skill-files", case, ok))
    assert ok, msg


def test_a_mixture_skill_round_trips_and_its_label_is_checked(tmp_path):
    lib = SkillLibrary({"pick": Skill("pick", _model("pick", 1, mixture=True))})
    d = lib.save(tmp_path / "mix")
    assert type(SkillLibrary.load(d)["pick"].model).__name__ == "ProMPMixture"
    doc = _index(d)
    doc["skills"][0]["model"] = "ProMP"
    _write_index(d, doc)
    with pytest.raises(ModelFileError, match="model"):
        SkillLibrary.load(d)


@pytest.mark.parametrize("n_demos", [10**6, 2, True, "12"])
def test_absurd_demo_counts_are_refused_before_teaching(n_demos):
    with pytest.raises(InvalidParameterError, match="n_demos"):
        SkillLibrary().teach(None, n_demos=n_demos, skills=("pick",))
    TALLY.append(("skill-files", f"n_demos={n_demos!r}", True))
