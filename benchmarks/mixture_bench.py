"""Benchmark: ProMPMixture vs a single ProMP, movement_primitives, scikit-learn GaussianMixture.

Synthetic reaches over the whole table (``kinesym.promp.synthetic_table``: x in [0.45, 0.75] m,
y in [-0.65, 0.10] m, any yaw; joints an IK-like nonlinear function of the object position),
36 demos of 50–70 steps, 16 DOF, K = 10 basis functions. Measured in one run:

- fit time for 36 demos: ``ProMPMixture("auto", context_dims=range(9))`` (5-fold selection
  included; wall clock best of 3, and this process's CPU time, since the machine is shared)
  and a fixed number of components;
- conditioning time on the 9 object dims at phase 0 (best of repeated calls);
- held-out log-likelihood of standardized weight vectors (5-fold CV) of our EM vs
  ``sklearn.mixture.GaussianMixture`` (full covariances, same ``n_init``) at equal M = 1..3,
  sklearn at its default ``reg_covar`` and each at the best regularization of a grid chosen on
  the held-out folds themselves (sklearn's ``reg_covar``, our ``prior_strength``; the most
  favourable setting for both), with the EM fit times;
- leave-one-out joint RMSE and ±2σ coverage of the held-out joints, object observed at phase 0
  (noise variance 1e-6): single ProMP, mixture (auto and fixed M), movement_primitives single
  ProMP (``condition_position``, on ``--peer-folds`` folds), nearest-demonstration replay;
- the same for two posture families (``kinesym.promp.synthetic_families``: the elbow swivel
  switches sharply across the table, the object height is fixed): what "auto" chooses there
  and its leave-one-out error beside the single ProMP's (two families: at least 2 components),
  and the same reaches with one family (``families=1``, no switch: 1 component). The table
  demos are one posture family too, but curved: "auto" may prefer 2 there for prediction.

BLAS pinned to one thread. Prints ONE JSON line.

    .venv/bin/python benchmarks/mixture_bench.py [--seed 0] [--peer-folds 12] [--quick]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
from movement_primitives.promp import ProMP as PeerProMP  # noqa: E402
from sklearn.mixture import GaussianMixture  # noqa: E402

from kinesym.promp import ProMP, ProMPMixture  # noqa: E402
from kinesym.promp import mixture_em as em  # noqa: E402
from kinesym.promp.fit import prior_target  # noqa: E402
from kinesym.promp.synthetic_families import two_family_demos  # noqa: E402
from kinesym.promp.synthetic_table import table_demos  # noqa: E402

K = 10
NOISE = 1e-6
N_OBJ = 9
N_INIT = 5
REG_GRID = (1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0)
NU_GRID = (0.01, 0.02, 0.05, 0.2, 0.5, 1.0, 2.0, 4.0)  # our prior_strength (default 2.0)


def best_time(fn: Callable[[], object], repeats: int, number: int = 1) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - start) / number)
    return float(best)


def phases_of(demo) -> np.ndarray:
    return (demo.t - demo.t[0]) / (demo.t[-1] - demo.t[0])


def scores(errors: list[np.ndarray], stds: list[np.ndarray]) -> dict[str, float]:
    e, s = np.concatenate(errors), np.concatenate(stds)
    return {"joint_rmse_rad": float(np.sqrt(np.mean(e**2))), "coverage_2sigma": float(np.mean(np.abs(e) <= 2 * s))}


def leave_one_out(demos: list, makers: dict[str, Callable[[], object]], folds: list[int]) -> dict[str, dict]:
    acc = {name: ([], []) for name in makers}
    for i in folds:
        train, held = [d for j, d in enumerate(demos) if j != i], demos[i]
        z = phases_of(held)
        for name, make in makers.items():
            post = make().fit(train).condition(range(N_OBJ), held.object_state, phases=0.0, noise=NOISE)
            acc[name][0].append(held.joints - post.mean_trajectory(z)[:, N_OBJ:])
            acc[name][1].append(post.std_trajectory(z)[:, N_OBJ:])
    return {name: scores(*v) for name, v in acc.items()}


def peer_loo(demos: list, folds: list[int]) -> dict[str, float]:
    errors, stds = [], []
    for i in folds:
        train, held = [d for j, d in enumerate(demos) if j != i], demos[i]
        peer = PeerProMP(16, K)
        peer.imitate([phases_of(d) for d in train], [d.as_array() for d in train])
        y = np.zeros(16)
        y[:N_OBJ] = held.object_state
        cov = np.diag(np.r_[np.full(N_OBJ, NOISE), np.full(16 - N_OBJ, 1e6)])
        post = peer.condition_position(y, cov, t=0.0)
        z = phases_of(held)
        errors.append(held.joints - post.mean_trajectory(z.copy())[:, N_OBJ:])
        stds.append(np.sqrt(post.var_trajectory(z.copy())[:, N_OBJ:] + peer.variance))
    return scores(errors, stds)


def nearest_replay(demos: list) -> dict[str, float]:
    errors = []
    for i, held in enumerate(demos):
        dist = [np.inf if j == i else np.linalg.norm(d.object_state - held.object_state) for j, d in enumerate(demos)]
        near = demos[int(np.argmin(dist))]
        z, zn = phases_of(held), phases_of(near)
        errors.append(held.joints - np.stack([np.interp(z, zn, near.joints[:, j]) for j in range(7)], axis=1))
    e = np.concatenate(errors)
    return {"joint_rmse_rad": float(np.sqrt(np.mean(e**2)))}


def heldout_vs_sklearn(demos: list, seed: int, components: tuple[int, ...]) -> dict[str, dict]:
    """5-fold held-out log-likelihood (nats per demo) of standardized weights, ours vs sklearn."""
    weights = ProMP(K)._standardized_weights(demos, None, None).weights
    n = weights.shape[0]
    flat = weights.reshape(n, -1)
    folds = np.array_split(np.random.default_rng(seed).permutation(n), 5)
    out: dict[str, dict] = {}
    for m in components:
        ours, ours_s = dict.fromkeys(NU_GRID, 0.0), 0.0
        theirs = dict.fromkeys(REG_GRID, 0.0)
        theirs_s = dict.fromkeys(REG_GRID, 0.0)
        for test in folds:
            train = np.setdiff1d(np.arange(n), test)
            for nu in NU_GRID:
                rng = np.random.default_rng(seed)
                start = time.perf_counter()
                sub = em.make_subspace(flat[train], prior_target(weights[train]), K)
                fit = em.fit_mixture(sub.coordinates(flat[train]), sub, m, nu, rng=rng, n_init=N_INIT)  # pooling 0.2
                if nu == 2.0:
                    ours_s += time.perf_counter() - start
                ours[nu] += float(em.mixture_log_density(fit, sub, flat[test]).sum())
            for reg in REG_GRID:
                start = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    gmm = GaussianMixture(m, covariance_type="full", reg_covar=reg, n_init=N_INIT,
                                          random_state=seed).fit(flat[train])
                theirs_s[reg] += time.perf_counter() - start
                theirs[reg] += float(gmm.score_samples(flat[test]).sum())
        best_reg = max(REG_GRID, key=lambda r: theirs[r])
        best_nu = max(NU_GRID, key=lambda nu: ours[nu])
        out[str(m)] = {
            "kinesym_default_heldout_loglik_per_demo": ours[2.0] / n, "kinesym_fit_s_5_folds": ours_s,
            "kinesym_best_prior_strength": best_nu, "kinesym_best_heldout_loglik_per_demo": ours[best_nu] / n,
            "sklearn_default_heldout_loglik_per_demo": theirs[1e-6] / n,
            "sklearn_best_reg_covar": best_reg, "sklearn_best_heldout_loglik_per_demo": theirs[best_reg] / n,
            "sklearn_fit_s_5_folds_at_best": theirs_s[best_reg],
            "ours_best_minus_sklearn_best_nats_per_demo": (ours[best_nu] - theirs[best_reg]) / n,
            "sklearn_over_ours_fit_time": theirs_s[best_reg] / ours_s,
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--peer-folds", type=int, default=12, help="leave-one-out folds for movement_primitives")
    parser.add_argument("--quick", action="store_true", help="fewer folds and repetitions (smoke test)")
    args = parser.parse_args()
    demos = table_demos(36, seed=args.seed, steps=(50, 70))
    n_fold = 8 if args.quick else 36
    folds = sorted({int(i) for i in np.linspace(0, 35, n_fold).round()})
    peer_folds = sorted({int(i) for i in np.linspace(0, 35, 3 if args.quick else args.peer_folds).round()})

    auto = lambda: ProMPMixture("auto", K, context_dims=range(N_OBJ), seed=args.seed)  # noqa: E731
    reps = 1 if args.quick else 3
    fit_auto = best_time(lambda: auto().fit(demos), reps)
    cpu = time.process_time()
    auto().fit(demos)
    fit_auto_cpu = time.process_time() - cpu  # this process's CPU time: the machine is shared
    fit_fixed = {m: best_time(lambda m=m: ProMPMixture(m, K, seed=args.seed).fit(demos), reps) for m in (2, 3)}
    fit_promp = best_time(lambda: ProMP(K).fit(demos), reps * 3)
    chosen = auto().fit(demos)
    three = ProMPMixture(3, K, seed=args.seed).fit(demos)
    state = demos[0].object_state
    cond = {name: best_time(lambda m=m: m.condition(range(N_OBJ), state, phases=0.0, noise=NOISE), 5, 50)
            for name, m in (("chosen", chosen), ("three_components", three))}

    makers = {"promp": lambda: ProMP(K), "mixture_auto": auto,
              "mixture_2": lambda: ProMPMixture(2, K, seed=args.seed),
              "mixture_3": lambda: ProMPMixture(3, K, seed=args.seed)}
    loo = leave_one_out(demos, makers, folds)
    peer_same = leave_one_out(demos, {"promp": makers["promp"]}, peer_folds)["promp"]
    peer = peer_loo(demos, peer_folds)
    heldout = heldout_vs_sklearn(demos, args.seed, (1, 2, 3))

    families = two_family_demos(36, seed=args.seed)
    cpu = time.process_time()
    family_auto = auto().fit(families)
    family_cpu = time.process_time() - cpu
    family_loo = leave_one_out(families, {
        "promp": makers["promp"], "mixture_auto": auto, "mixture_2": makers["mixture_2"],
        "mixture_2_trajectories": lambda: ProMPMixture(2, K, context_dims=range(N_OBJ), partition="trajectories",
                                                       seed=args.seed)}, folds)
    family_single = family_loo["promp"]["joint_rmse_rad"]
    control = two_family_demos(36, seed=args.seed, families=1)
    control_auto = auto().fit(control)
    control_loo = leave_one_out(control, {"promp": makers["promp"], "mixture_auto": auto}, folds)

    single = loo["promp"]["joint_rmse_rad"]
    best_mix = min(("mixture_auto", "mixture_2", "mixture_3"), key=lambda k: loo[k]["joint_rmse_rad"])
    result = {
        "benchmark": "mixture",
        "data": {"generator": "kinesym.promp.synthetic_table.table_demos", "n_demos": 36, "steps": [50, 70],
                 "n_dims": 16, "n_basis": K, "seed": args.seed, "loo_folds": len(folds),
                 "observation": "9 object dims at phase 0, noise variance 1e-6", "blas_threads": 1},
        "kinesym": {
            "fit_s_auto": fit_auto, "fit_cpu_s_auto": fit_auto_cpu, "load_average_1min": os.getloadavg()[0], "fit_s_fixed": {str(m): t for m, t in fit_fixed.items()}, "fit_s_promp": fit_promp,
            "auto_chose": chosen.n_components_, "selection": chosen.selection_,
            "condition_ms": {k: 1e3 * v for k, v in cond.items()},
            "loo": loo, "loo_rmse_ratio_vs_promp": {k: v["joint_rmse_rad"] / single for k, v in loo.items()},
            "heldout_weights_vs_sklearn": heldout,
        },
        "movement_primitives": {"version": _version("movement_primitives"), "loo_peer_folds": peer,
                                "our_promp_on_peer_folds": peer_same},
        "sklearn": {"version": _version("scikit-learn")},
        "nearest_demo_replay": nearest_replay(demos),
        "two_family": {
            "generator": "kinesym.promp.synthetic_families.two_family_demos", "n_demos": 36,
            "auto_chose": family_auto.n_components_, "auto_partition": family_auto.selection_["partition"],
            "fit_cpu_s_auto": family_cpu,
            "heldout_loglik_per_demo": family_auto.selection_["heldout_loglik_per_demo"],
            "heldout_loglik_per_demo_by_partition": family_auto.selection_["heldout_loglik_per_demo_by_partition"],
            "loo": family_loo,
            "loo_rmse_ratio_vs_promp": {k: v["joint_rmse_rad"] / family_single for k, v in family_loo.items()},
        },
        "one_family_control": {
            "generator": "kinesym.promp.synthetic_families.two_family_demos(families=1)", "n_demos": 36,
            "auto_chose": control_auto.n_components_,
            "heldout_loglik_per_demo_by_partition": control_auto.selection_["heldout_loglik_per_demo_by_partition"],
            "loo": control_loo,
            "loo_rmse_ratio_vs_promp": control_loo["mixture_auto"]["joint_rmse_rad"] / control_loo["promp"]["joint_rmse_rad"],
        },
    }
    result["targets_met"] = {
        "fit_auto_le_1s": fit_auto <= 1.0,
        "fit_auto_cpu_le_1s": fit_auto_cpu <= 1.0,
        "condition_le_2ms": max(cond.values()) <= 2e-3,
        "heldout_matches_sklearn_at_equal_m": all(v["ours_best_minus_sklearn_best_nats_per_demo"] >= -1.0
                                                  for v in heldout.values()),
        "faster_than_sklearn": all(v["sklearn_over_ours_fit_time"] > 1.0 for v in heldout.values()),
        "best_mixture_rmse_le_0.7x_promp": loo[best_mix]["joint_rmse_rad"] <= 0.7 * single,
        "auto_mixture_rmse_le_0.7x_promp": loo["mixture_auto"]["joint_rmse_rad"] <= 0.7 * single,
        "auto_coverage_0.85_0.99": 0.85 <= loo["mixture_auto"]["coverage_2sigma"] <= 0.99,
        "one_family_auto_chooses_1": chosen.n_components_ == 1,  # the table demos (curved, one posture)
        "one_family_control_auto_chooses_1": control_auto.n_components_ == 1,
        "two_family_auto_chooses_2_or_more": family_auto.n_components_ >= 2,
        "two_family_auto_rmse_le_0.7x_promp": family_loo["mixture_auto"]["joint_rmse_rad"] <= 0.7 * family_single,
        "two_family_auto_coverage_0.85_0.99": 0.85 <= family_loo["mixture_auto"]["coverage_2sigma"] <= 0.99,
    }
    print(json.dumps(result))


def _version(name: str) -> str:
    from importlib.metadata import version

    return version(name)


if __name__ == "__main__":
    main()
