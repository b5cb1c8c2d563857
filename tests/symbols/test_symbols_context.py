"""Context variables: what the episode fixes is not an effect, but a tight effect stays one.

An object put into a fixed tray lands within a centimetre of its centre, a little differently
in each episode (the layout moves the approach). Those few millimetres are constant inside an
episode, so the within-episode spread is small against the overall one, the signature of a
context variable. Taken as context, the tray position would drop out of the effect symbol
("anything else"), and no symbol could tell one tray from the other.
"""

from __future__ import annotations

import numpy as np

from kinesym.symbols import OptionDataset, learn_model
from kinesym.symbols.partition import CONTEXT_MIN_SPREAD, context_variables

TRAYS = {"place_a": (0.55, -0.02), "place_b": (0.55, -0.56)}
OPTIONS = ("pick", "place_a", "place_b")
NAMES = ("x", "y", "held")


def _tray_effect(rng: np.random.Generator, n_episodes: int = 12, per_episode: int = 3):
    """Tray landings: a per-episode offset of a few mm plus 1 mm noise, and one that fell off."""
    X, ep = [], []
    for e in range(n_episodes):
        offset = rng.normal(0.0, 0.008, 2)
        for _ in range(per_episode):
            X.append(np.array(TRAYS["place_a"]) + offset + rng.normal(0.0, 0.001, 2))
            ep.append(e)
    X.append(np.array([0.26, -0.60]))  # in one more episode it fell off the table, seen on the floor
    ep.append(n_episodes)
    return np.array(X), np.array(ep)


def test_a_tight_tray_landing_is_an_effect_and_a_wide_layout_value_context():
    rng = np.random.default_rng(0)
    X, ep = _tray_effect(rng)
    scale = np.array([0.2, 0.25])  # the variables' spread over all visited states
    assert context_variables(X, ep).all()  # the bare within/overall test calls the landing context
    assert not context_variables(X, ep, CONTEXT_MIN_SPREAD * scale).any()
    # a value set by the layout (constant in an episode, spread over the table) stays context
    wide = np.repeat(rng.uniform(0.4, 0.9, (13, 2)), 3, axis=0)[:len(ep)] + rng.normal(0.0, 0.001, (len(ep), 2))
    assert context_variables(wide, ep, CONTEXT_MIN_SPREAD * scale).all()


def _two_tray_data(seed: int = 0) -> OptionDataset:
    """Episodes of pick / place into one of two trays, the object starting anywhere on the table."""
    rng = np.random.default_rng(seed)
    rows: dict[str, list] = {k: [] for k in ("s", "option", "s_next", "episode")}
    for e in range(30):
        offset = rng.normal(0.0, 0.008, 2)
        s = np.array([rng.uniform(0.5, 0.7), rng.uniform(-0.4, -0.2), 0.0])
        for _ in range(6):
            if s[2] < 0.5:
                o, s2 = 0, np.array([0.0, 0.0, 1.0])
            else:
                o = 1 + int(rng.integers(2))
                spot = np.array(TRAYS[OPTIONS[o]]) + offset + rng.normal(0.0, 0.001, 2)
                if e == 3:
                    spot = np.array([0.26, -0.60])  # in one episode it fell off the table
                s2 = np.array([*spot, 0.0])
            for key, v in (("s", s), ("option", o), ("s_next", s2), ("episode", e)):
                rows[key].append(v)
            s = s2
    s, s_next = np.array(rows["s"]), np.array(rows["s_next"])
    held = s[:, 2] > 0.5
    available = np.stack([~held, held, held], axis=1)
    n = len(s)
    return OptionDataset("two_trays", NAMES, OPTIONS, s, np.array(rows["option"]), -np.ones(n), s_next,
                         np.zeros(n, bool), available, np.array(rows["episode"]))


def test_each_tray_gets_its_own_symbol_that_holds_in_no_other_place():
    data = _two_tray_data()
    model = learn_model(data, seed=0)
    in_tray = {}
    for option, (tx, ty) in TRAYS.items():
        op = next(op for op in model.operators if op.option == option)
        added = [model.symbol(n) for o in op.outcomes for n in o.add]
        position = [sym for sym in added if {0, 1} <= set(sym.constrained)]
        assert position, f"{option}'s effect on x, y is unconstrained"
        in_tray[option] = position[0].name
        assert position[0].name in model.abstract_state(np.array([tx + 0.004, ty - 0.003, 0.0]))
    assert in_tray["place_a"] != in_tray["place_b"]
    a_state = model.abstract_state(np.array([*TRAYS["place_a"], 0.0]))
    b_state = model.abstract_state(np.array([*TRAYS["place_b"], 0.0]))
    assert in_tray["place_a"] not in b_state and in_tray["place_b"] not in a_state
    table = model.abstract_state(np.array([0.6, -0.3, 0.0]))
    assert not {in_tray["place_a"], in_tray["place_b"]} & table
