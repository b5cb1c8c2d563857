"""ProMPMixture: EM recovers known components, one component is the ProMP, conditioning is the
closed-form mixture posterior, files round-trip, bad input raises KinesymError."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from kinesym.cli import main
from kinesym.errors import (
    ConditioningError,
    DemonstrationError,
    InvalidParameterError,
    KinesymError,
    ModelFileError,
    ModelNotFittedError,
)
from kinesym.io import load_npz, save_npz
from kinesym.promp import ProMP, ProMPMixture, load_motion_model, save_demonstrations
from kinesym.promp.mixture_store import KIND
from kinesym.promp.store import MAX_DURATION_S

Z = np.linspace(0.0, 1.0, 30)
CURVES = (  # three well-separated 2-DOF movement classes
    lambda z: np.stack([np.sin(2 * np.pi * z), z], axis=1),
    lambda z: np.stack([-1.0 + z**2, 2.0 - z], axis=1),
    lambda z: np.stack([2.0 * np.cos(np.pi * z), -1.5 * z], axis=1),
)
SIZES = (16, 12, 8)


def _clustered(seed: int = 0) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(seed)
    trajs, labels = [], []
    for label, (curve, size) in enumerate(zip(CURVES, SIZES, strict=True)):
        for _ in range(size):
            offset = rng.normal(0.0, 0.08, 2) + rng.normal(0.0, 0.08, 2) * Z[:, None]
            trajs.append(curve(Z) + offset + rng.normal(0.0, 0.005, (Z.shape[0], 2)))
            labels.append(label)
    order = rng.permutation(len(trajs))
    return [trajs[i] for i in order], np.array(labels)[order]


@pytest.fixture(scope="module")
def clustered():
    return _clustered()


@pytest.fixture(scope="module")
def mixture(clustered):
    return ProMPMixture(3, n_basis=5, seed=1).fit(clustered[0])


def _match(model: ProMPMixture) -> list[int]:
    """Component index of each true class, by mean-trajectory distance."""
    means = [c.mean_trajectory(Z) for c in model.components_]
    return [int(np.argmin([np.abs(m - curve(Z)).max() for m in means])) for curve in CURVES]


def test_em_recovers_the_components_means_and_gating(mixture, clustered):
    trajs, labels = clustered
    match = _match(mixture)
    assert sorted(match) == [0, 1, 2]
    for label, comp in enumerate(match):
        members = [t for t, lab in zip(trajs, labels, strict=True) if lab == label]
        assert mixture.gating_[comp] == pytest.approx(len(members) / len(trajs), abs=1e-4)
        # the component's mean is that class's own ProMP mean (hard responsibilities)
        own = ProMP(n_basis=5).fit(members)
        np.testing.assert_allclose(mixture.components_[comp].mean_trajectory(Z), own.mean_trajectory(Z), atol=1e-4)
        assert np.abs(mixture.components_[comp].mean_trajectory(Z) - CURVES[label](Z)).max() < 0.1
    assert mixture.em_["converged"]


def test_auto_chooses_the_true_number_of_components(clustered):
    model = ProMPMixture("auto", n_basis=5, seed=0).fit(clustered[0])
    assert model.n_components_ == 3
    scores = model.selection_["heldout_loglik_per_demo"]
    assert scores["3"] > scores["1"] and model.selection_["method"] == "heldout_loglik"
    predictive = ProMPMixture("auto", n_basis=5, context_dims=[0], seed=0).fit(clustered[0])
    assert predictive.selection_["method"] == "heldout_predictive_loglik"
    assert predictive.n_components_ >= 2  # knowing dim 0 tells the class, and so dim 1


def test_one_component_equals_the_promp(demos, model):
    mix = ProMPMixture(1, n_basis=6).fit(demos)
    comp = mix.components_[0]

    def close(a, b):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8 * max(1.0, float(np.abs(b).max())))

    close(comp.weight_mean, model.weight_mean)
    close(comp.weight_cov, model.weight_cov)
    state, z = demos[3].object_state, np.linspace(0, 1, 40)
    for post_m, post_p in [
        (mix.condition(range(9), state, phases=0.0, noise=1e-6), model.condition(range(9), state, phases=0.0, noise=1e-6)),
        (mix.condition(range(9), state, phases=z, noise=1e-4), model.condition(range(9), state, phases=z, noise=1e-4)),
        (mix.condition_context(state, noise=1e-5), model.condition_context(state, noise=1e-5)),
    ]:
        close(post_m.mean_trajectory(z), post_p.mean_trajectory(z))
        close(post_m.std_trajectory(z), post_p.std_trajectory(z))
        close(post_m.cov_trajectory(z[:5]), post_p.cov_trajectory(z[:5]))
        close(post_m.most_probable().weight_cov, post_p.weight_cov)
        assert post_m.gating_.tolist() == [1.0]
    joints = demos[0].joints[::10]
    zz = np.linspace(0, 1, joints.shape[0])
    assert mix.log_likelihood(joints, zz, range(9, 16)) == pytest.approx(model.log_likelihood(joints, zz, range(9, 16)))
    close(mix.mean_velocity(z), model.mean_velocity(z))


def _dense_posterior(model: ProMPMixture, dim: int, phases: np.ndarray, values: np.ndarray, noise: float):
    """Closed-form mixture posterior with dense matrices: per-component Gaussian update and Bayes gating."""
    k, d = model.n_basis, model.n_dims_
    phi = model.basis(phases)
    H = np.zeros((phases.shape[0], d * k))
    H[:, dim * k:(dim + 1) * k] = phi
    log_w, posts = [], []
    for g, comp in zip(model.gating_, model.components_, strict=True):
        mu, sigma = comp.weight_mean, comp.weight_cov
        S = H @ sigma @ H.T + noise * np.eye(phases.shape[0])
        gain = np.linalg.solve(S, H @ sigma).T
        posts.append((mu + gain @ (values - H @ mu), sigma - gain @ H @ sigma))
        log_w.append(np.log(g) + multivariate_normal(H @ mu, S).logpdf(values))
    log_w = np.array(log_w)
    gating = np.exp(log_w - log_w.max())
    return gating / gating.sum(), posts


@pytest.mark.parametrize("phases", [np.array([0.1, 0.3, 0.5]), np.linspace(0.05, 0.6, 12)])  # 12 > K: compressed
def test_conditioning_matches_the_closed_form_mixture_posterior(mixture, phases):
    # halfway between classes 0 and 1 on dim 0, so more than one component keeps weight
    values = 0.5 * (CURVES[0](phases)[:, 0] + CURVES[1](phases)[:, 0])
    noise = 0.3
    post = mixture.condition(0, values, phases=phases, noise=noise)
    gating, dense = _dense_posterior(mixture, 0, phases, values, noise)
    assert np.sum(gating > 1e-3) >= 2
    np.testing.assert_allclose(post.gating_, gating, atol=1e-8)
    np.testing.assert_allclose(mixture.responsibilities(0, values, phases=phases, noise=noise), gating, atol=1e-8)
    k, d = mixture.n_basis, mixture.n_dims_
    phi = mixture.basis(Z)
    means, variances = [], []
    for comp, (mu, sigma) in zip(post.components_, dense, strict=True):
        np.testing.assert_allclose(comp.weight_mean, mu, atol=1e-8)
        np.testing.assert_allclose(comp.weight_cov, sigma, atol=1e-8)
        means.append(np.stack([phi @ mu[j * k:(j + 1) * k] for j in range(d)], axis=1))
        variances.append(np.stack([np.einsum("tk,kl,tl->t", phi, sigma[j * k:(j + 1) * k, j * k:(j + 1) * k], phi)
                                   for j in range(d)], axis=1) + mixture.noise_var_)
    mean = np.einsum("k,ktd->td", gating, np.array(means))
    second = np.einsum("k,ktd->td", gating, np.array(variances) + np.array(means) ** 2)
    np.testing.assert_allclose(post.mean_trajectory(Z), mean, atol=1e-8)
    np.testing.assert_allclose(post.std_trajectory(Z), np.sqrt(second - mean**2), atol=1e-7)
    assert post.most_probable() is post.components_[int(np.argmax(gating))]
    assert mixture.conditioned_on == [] and post.conditioned_on[-1]["gating"] == pytest.approx(gating.tolist())


def test_save_load_round_trip(mixture, tmp_path):
    path = mixture.save(tmp_path / "mix.npz")
    back = ProMPMixture.load(path)
    assert isinstance(load_motion_model(path), ProMPMixture)
    np.testing.assert_array_equal(back.gating_, mixture.gating_)
    for a, b in zip(back.components_, mixture.components_, strict=True):
        np.testing.assert_array_equal(a.weight_mean, b.weight_mean)
        np.testing.assert_array_equal(a.weight_cov, b.weight_cov)
    assert back.dim_names_ == mixture.dim_names_ and back.n_demos_ == mixture.n_demos_
    np.testing.assert_array_equal(back.condition(0, 0.3, 0.2).mean_trajectory(Z),
                                  mixture.condition(0, 0.3, 0.2).mean_trajectory(Z))
    post = mixture.condition(1, [1.0], 0.0)
    again = ProMPMixture.load(post.save(tmp_path / "post.npz"))
    assert again.conditioned_on == post.conditioned_on
    np.testing.assert_array_equal(again.gating_, post.gating_)
    single = ProMP(n_basis=4).fit(_clustered()[0])
    assert isinstance(load_motion_model(single.save(tmp_path / "single.npz")), ProMP)


def _tampered(tmp_path, mixture, name, **changes):
    path = mixture.save(tmp_path / f"{name}.npz")
    arrays, meta = load_npz(path, KIND)
    for key, value in changes.items():
        (meta if key in meta else arrays)[key] = value(arrays, meta) if callable(value) else value
    return save_npz(tmp_path / f"{name}_bad.npz", KIND, arrays, meta)


def test_corrupt_files_raise_model_file_error(mixture, tmp_path):
    bad = {
        "gating": lambda a, m: a["gating"] * 0.5,  # does not sum to 1
        "weight_covs": lambda a, m: a["weight_covs"] - 10.0 * np.eye(a["weight_covs"].shape[1]),  # not PSD
        "n_components": 7,
        "weight_means": lambda a, m: a["weight_means"][:, :-1],
        "noise_var": lambda a, m: -a["noise_var"],
        "durations": lambda a, m: a["durations"] + MAX_DURATION_S,  # longer than a day, as a ProMP file
    }
    for key, value in bad.items():
        with pytest.raises(ModelFileError, match=key):
            ProMPMixture.load(_tampered(tmp_path, mixture, key, **{key: value}))
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(mixture.save(tmp_path / "whole.npz").read_bytes()[:200])
    pickled = tmp_path / "pickled.npz"
    pickled.write_bytes(b"\x80\x04K\x01.")
    demos_file = save_demonstrations(tmp_path / "demos.npz", _demos_for_cli())
    for path in (truncated, pickled, tmp_path / "missing.npz", demos_file):
        with pytest.raises(ModelFileError):
            load_motion_model(path)
        with pytest.raises(ModelFileError):
            ProMPMixture.load(path)


@pytest.mark.parametrize(
    "kwargs",
    [{"n_components": 0}, {"n_components": -2}, {"n_components": "two"}, {"n_components": True},
     {"n_components": 1.5}, {"max_components": 0}, {"n_init": 0}, {"max_iter": 0}, {"seed": "s"},
     {"n_basis": 0}, {"prior_strength": 0.0}, {"ridge": -1.0}, {"pooling": -0.1}, {"pooling": np.inf}],
)
def test_bad_parameters_raise(kwargs):
    with pytest.raises(InvalidParameterError):
        ProMPMixture(**kwargs)


def test_bad_data_and_bad_requests_raise(mixture, clustered):
    trajs = clustered[0]
    with pytest.raises(DemonstrationError):
        ProMPMixture(5).fit(trajs[:4])  # fewer demos than components
    nan = [t.copy() for t in trajs[:6]]
    nan[2][4, 1] = np.nan
    with pytest.raises(DemonstrationError):
        ProMPMixture(2).fit(nan)
    with pytest.raises(DemonstrationError):
        ProMPMixture(2).fit("demos.npz")
    with pytest.raises(ModelNotFittedError):
        ProMPMixture(2).condition(0, 0.0)
    with pytest.raises(ModelNotFittedError):
        ProMPMixture(2).mean_trajectory(Z)
    for args, kwargs in [((5, 0.0), {}), ((0, [0.0, 1.0]), {}), ((0, 0.0), {"noise": -1.0}),
                         ((0, 0.0), {"phases": 1.5}), ((0, np.nan), {}), (("nope", 0.0), {})]:
        with pytest.raises(ConditioningError):
            mixture.condition(*args, **kwargs)
    with pytest.raises(ConditioningError):
        mixture.responsibilities([0, 0], [0.0, 0.0])
    for n_components in (2, "auto"):
        with pytest.raises(KinesymError):
            ProMPMixture(n_components, context_dims=[9]).fit(trajs)  # no dim 9


def _demos_for_cli():
    from kinesym.promp.synthetic import reach_demos

    return reach_demos(10, steps=(30, 40), seed=5)


def test_cli_fits_and_conditions_either_kind(tmp_path, capsys):
    demos = _demos_for_cli()
    demo_path = save_demonstrations(tmp_path / "demos.npz", demos)
    mix_path, csv = tmp_path / "mix.npz", tmp_path / "traj.csv"
    assert main(["promp", "fit", str(demo_path), "--out", str(mix_path), "--n-basis", "5", "--components", "2"]) == 0
    fitted = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert fitted["model_kind"] == "promp-mixture" and fitted["n_components"] == 2
    state = [str(v) for v in demos[0].object_state]
    argv = ["promp", "condition", str(mix_path), "--dims", "0,1,2,3,4,5,6,7,8", "--values", *state, "--out", str(csv)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["model_kind"] == "promp-mixture" and sum(out["gating"]) == pytest.approx(1.0)
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    post = ProMPMixture.load(mix_path).condition(range(9), demos[0].object_state)
    np.testing.assert_allclose(table[:, 2:18], post.mean_trajectory(table[:, 0]), atol=1e-6)
    auto_path = tmp_path / "auto.npz"
    assert main(["promp", "fit", str(demo_path), "--out", str(auto_path), "--n-basis", "5",
                 "--components", "auto", "--context-dims", "0,1,2,3,4,5,6,7,8"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["selection"]["chosen"] >= 1
    assert main(["promp", "fit", str(demo_path), "--out", str(tmp_path / "x.npz"), "--components", "many"]) == 2
    assert "components" in capsys.readouterr().err
