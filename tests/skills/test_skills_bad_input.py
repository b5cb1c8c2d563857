"""Unknown skills, colours, regions and bad layouts are KinesymErrors (not physical failures)."""

from __future__ import annotations

import pytest

from kinesym.errors import KinesymError
from kinesym.sim.collab_scene import OBJECT_COLORS, REGIONS, Layout, ObjectLayout
from kinesym.skills import Skill, SkillLibrary


def test_unknown_skill(library, scene):
    with pytest.raises(KinesymError):
        library.run("juggle", scene)
    with pytest.raises(KinesymError):
        library["juggle"]
    with pytest.raises(KinesymError):
        Skill("juggle", library["pick"].model)
    with pytest.raises(KinesymError):
        SkillLibrary().teach(scene, skills=["juggle"])


@pytest.mark.parametrize("color", ["red", "orange", "pink", ""])
def test_unknown_colour(library, scene, color):
    with pytest.raises(KinesymError):
        library.run("pick", scene, color=color)


def test_colour_not_in_the_scene(library, scene):
    scene.reset(Layout((ObjectLayout("green", "box", 0.6, -0.3),)))
    with pytest.raises(KinesymError):
        library.run("pick", scene, color="blue")


def test_unknown_region_and_arguments(library, scene):
    with pytest.raises(KinesymError):
        library.run("place", scene, region="kitchen")
    with pytest.raises(KinesymError):
        library.run("pick", scene)  # no colour
    with pytest.raises(KinesymError):
        library.run("give", scene, color="green")


def test_bad_layouts():
    with pytest.raises(KinesymError):
        Layout(())  # zero objects
    with pytest.raises(KinesymError):
        Layout((ObjectLayout("green", "box", 0.6, -0.3), ObjectLayout("green", "prism", 0.7, -0.3)))
    with pytest.raises(KinesymError):
        ObjectLayout("orange", "box", 0.6, -0.3)  # the glove's colour
    with pytest.raises(KinesymError):
        ObjectLayout("green", "sphere", 0.6, -0.3)
    with pytest.raises(KinesymError):
        Layout.random(-1)


def test_too_few_demonstrations(scene):
    with pytest.raises(KinesymError):
        SkillLibrary().teach(scene, n_demos=2, skills=["pick"])


def test_random_layouts_are_seeded_and_follow_the_rules():
    assert Layout.random(7) == Layout.random(7)
    assert Layout.random(7) != Layout.random(8)
    far_counts = set()
    for seed in range(40):
        lay = Layout.random(seed)
        assert {o.shape for o in lay.objects} == {"box", "cylinder", "prism"}
        assert all(o.color in OBJECT_COLORS and o.color not in ("orange", "red") for o in lay.objects)
        far = [o for o in lay.objects if o.x > 0.9]
        far_counts.add(len(far))
        assert Layout.from_dict(lay.to_dict()) == lay
    assert far_counts == {0, 1}  # some layouts need the human's help
    assert len(REGIONS) >= 2 and all(r.extent[0] > 0.1 for r in REGIONS.values())
