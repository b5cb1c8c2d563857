"""Posture families: "auto" finds two where the swivel switches and one where it does not; a
family mixture predicts held-out reaches better than one ProMP, calibrated; its gate is the
softmax of the context and survives a file round trip."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.promp import ProMP, ProMPMixture
from kinesym.promp.synthetic_families import one_family_demos, two_family_demos

K = 10
CONTEXT = range(9)
FOLDS = tuple(range(0, 36, 3))


def _auto(max_components: int = 4) -> ProMPMixture:
    return ProMPMixture("auto", K, context_dims=CONTEXT, max_components=max_components, seed=0)


def _loo(demos, make) -> tuple[float, float]:
    errors, stds = [], []
    for i in FOLDS:
        held = demos[i]
        post = make().fit([d for j, d in enumerate(demos) if j != i]).condition(
            CONTEXT, held.object_state, phases=0.0, noise=1e-6)
        z = (held.t - held.t[0]) / (held.t[-1] - held.t[0])
        errors.append(held.joints - post.mean_trajectory(z)[:, 9:])
        stds.append(post.std_trajectory(z)[:, 9:])
    e, s = np.concatenate(errors), np.concatenate(stds)
    return float(np.sqrt(np.mean(e**2))), float(np.mean(np.abs(e) <= 2 * s))


@pytest.fixture(scope="module")
def two():
    return two_family_demos(36, seed=0, steps=(20, 30))


def test_auto_finds_two_families_and_predicts_better_than_one_promp(two):
    model = _auto().fit(two)
    assert model.n_components_ >= 2 and model.selection_["partition"] == "trajectories"
    # each component is one family: its mean swivel at the goal has the family's sign
    families = np.array([d.meta["family"] for d in two])
    swivel = [c.mean_trajectory(np.array([1.0]))[0, 11] for c in model.components_]
    assert min(swivel) < -0.7 and max(swivel) > 0.7
    single_rmse, _ = _loo(two, lambda: ProMP(K))
    mix_rmse, coverage = _loo(two, lambda: _auto(max_components=2))  # 1 or 2: a fast selection
    assert mix_rmse <= 0.7 * single_rmse
    assert 0.85 <= coverage <= 0.99
    # the gate picks each demo's own family from its object state
    for demo, family in zip(two[::5], families[::5], strict=True):
        post = model.condition(CONTEXT, demo.object_state, phases=0.0, noise=1e-6)
        assert np.sign(post.most_probable().mean_trajectory(np.array([1.0]))[0, 11]) == (1 if family else -1)


def test_auto_keeps_one_component_on_one_family():
    model = _auto().fit(one_family_demos(36, seed=0, steps=(20, 30)))
    assert model.n_components_ == 1


def test_gated_conditioning_is_the_softmax_then_each_components_conditional(two, tmp_path):
    model = ProMPMixture(2, K, context_dims=CONTEXT, partition="trajectories", seed=0).fit(two)
    gate = model.gate_
    state = two[3].object_state
    post = model.condition(CONTEXT, state, phases=0.0, noise=1e-6)
    a = gate.coef @ ((state - gate.center) / gate.spread) + gate.intercept
    np.testing.assert_allclose(post.gating_, np.exp(a - a.max()) / np.exp(a - a.max()).sum(), atol=1e-12)
    for comp, prior in zip(post.components_, model.components_, strict=True):
        own = prior.condition(CONTEXT, state, phases=0.0, noise=1e-6)
        np.testing.assert_allclose(comp.weight_mean, own.weight_mean, atol=1e-10)
    # any other observation is gated by its evidence (the unchanged Bayes rule)
    other = model.condition([9], [0.1], phases=0.0)
    assert not np.allclose(other.gating_, model.gate_.log_probs(state))
    back = ProMPMixture.load(model.save(tmp_path / "families.npz"))
    assert back.partition == "trajectories"
    again = back.condition(CONTEXT, state, phases=0.0, noise=1e-6)
    np.testing.assert_allclose(again.gating_, post.gating_, atol=1e-12)
    np.testing.assert_allclose(again.mean_trajectory(np.linspace(0, 1, 5)),
                               post.mean_trajectory(np.linspace(0, 1, 5)), atol=1e-10)


def test_a_corrupt_gate_raises_model_file_error(two, tmp_path):
    from kinesym.errors import ModelFileError
    from kinesym.io import load_npz, save_npz
    from kinesym.promp.mixture_store import KIND

    path = ProMPMixture(2, 4, context_dims=CONTEXT, partition="trajectories", seed=0).fit(two[:12]).save(
        tmp_path / "m.npz")
    arrays, meta = load_npz(path, KIND)
    for name, change in {"coef": lambda g: g["coef"][:1], "dims": lambda g: [0, 0, 1, 2, 3, 4, 5, 6, 7],
                         "spread": lambda g: [-1.0] * 9, "center": lambda g: "x"}.items():
        bad = {**meta, "gate": {**meta["gate"], name: change(meta["gate"])}}
        with pytest.raises(ModelFileError, match="gate"):
            ProMPMixture.load(save_npz(tmp_path / f"bad_{name}.npz", KIND, arrays, bad))


def test_cli_fits_a_family_mixture(two, tmp_path, capsys):
    import json

    from kinesym.cli import main
    from kinesym.promp import save_demonstrations

    demos = save_demonstrations(tmp_path / "demos.npz", two)
    out = tmp_path / "families.npz"
    assert main(["promp", "fit", str(demos), "--out", str(out), "--components", "2", "--partition", "trajectories",
                 "--context-dims", "0,1,2,3,4,5,6,7,8"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["partition"] == "trajectories" and summary["gated_by_context"] is True
    assert ProMPMixture.load(out).gate_ is not None
    with pytest.raises(SystemExit) as exit_info:
        main(["promp", "fit", str(demos), "--out", str(out), "--components", "2", "--partition", "both"])
    assert exit_info.value.code == 2 and "--partition" in capsys.readouterr().err
