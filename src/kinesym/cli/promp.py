"""``kinesym promp``: fit an Interaction ProMP (or a mixture of them), condition it on observations.

    kinesym promp fit DEMOS.npz --out MODEL.npz [--n-basis K] [--components N|auto]
        [--context-dims 0,...,8] [--partition auto|weights|trajectories] [--seed S] [--plot PNG]
    kinesym promp condition MODEL.npz --dims x y z --values 0.6 -0.1 0.0 [--phases 0]
        [--noise 1e-6] [--context] --out TRAJ.csv [--plot PNG] [--demos DEMOS.npz]

Without ``--components`` ``fit`` writes a single ProMP; with it a :class:`ProMPMixture`
(``auto``: the number of components by held-out likelihood, scored on predicting the other
dims from ``--context-dims`` when given; ``--partition``: components by EM over the weights,
posture families clustered on the trajectories, or whichever predicts best). ``condition`` reads either kind of model file; for
a mixture the CSV holds the conditioned mixture's mean and moment-matched std, and the JSON
line its component probabilities.

Each prints one JSON line on stdout; bad input is one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from kinesym.cli._common import add_number_list, console, emit_json
from kinesym.errors import ConditioningError, InvalidParameterError
from kinesym.io import atomic_write_text
from kinesym.promp import DEFAULT_NOISE, ProMP, ProMPMixture, load_demonstrations, load_motion_model


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("promp", help="fit and condition Interaction ProMPs",
                                   description="Probabilistic movement primitives over the object–robot state.")
    sub = parser.add_subparsers(dest="promp_command", metavar="ACTION", required=True)

    fit = sub.add_parser("fit", help="learn a ProMP from a demonstrations .npz")
    fit.add_argument("demos", metavar="DEMOS.npz", help="file written by kinesym.promp.save_demonstrations")
    fit.add_argument("--out", required=True, metavar="MODEL.npz", help="where to write the model")
    fit.add_argument("--n-basis", type=int, default=10, help="basis functions per DOF (default 10)")
    fit.add_argument("--width", type=float, default=1.0, help="RBF width in centre spacings (default 1)")
    fit.add_argument("--prior-strength", type=float, default=2.0,
                     help="Normal-inverse-Wishart pseudo-demonstrations (default 2)")
    fit.add_argument("--components", default=None, metavar="N|auto",
                     help="fit a mixture of N ProMPs, or choose N by held-out likelihood (default: one ProMP)")
    fit.add_argument("--context-dims", nargs="+", default=None, metavar="DIM",
                     help="dims the model will be conditioned on (scores --components auto)")
    fit.add_argument("--partition", choices=("auto", "weights", "trajectories"), default="auto",
                     help="how a mixture finds its components: EM over the weights, posture families "
                          "clustered on the trajectories, or (auto) whichever predicts held-out demos best")
    fit.add_argument("--seed", type=int, default=0, help="seed of the mixture's EM initializations (default 0)")
    fit.add_argument("--plot", metavar="PNG", default=None, help="figure of demos and the prior band")
    fit.set_defaults(handler=_fit, output_kinds={"out": "file"})

    cond = sub.add_parser("condition", help="condition a ProMP on observed dims; write the trajectory CSV")
    cond.add_argument("model", metavar="MODEL.npz")
    cond.add_argument("--dims", nargs="+", required=True,
                      help="observed dims: indices or names, space- or comma-separated")
    add_number_list(cond, "--values", required=True, metavar="V",
                    help="observed values: len(dims) numbers, or len(phases)*len(dims) phase-major "
                         "(space- or comma-separated; negative numbers welcome: --values -0.19 0.0)")
    add_number_list(cond, "--phases", default=[0.0], metavar="Z",
                    help="phases in [0, 1] of the observations, space- or comma-separated (default 0)")
    cond.add_argument("--noise", type=float, default=DEFAULT_NOISE,
                      help=f"observation noise variance, units² (default {DEFAULT_NOISE:g})")
    cond.add_argument("--context", action="store_true",
                      help="static-context mode: the values are the dims' phase averages (ignores --phases)")
    cond.add_argument("--n-steps", type=int, default=100, help="rows of the output trajectory (default 100)")
    cond.add_argument("--out", required=True, metavar="TRAJ.csv", help="phase, time, mean and std per dim")
    cond.add_argument("--plot", metavar="PNG", default=None, help="figure: demos, prior and conditioned bands")
    cond.add_argument("--demos", metavar="DEMOS.npz", default=None, help="demonstrations to draw in --plot")
    cond.set_defaults(handler=_condition, output_kinds={"out": "file"})


def _fit(args: argparse.Namespace) -> int:
    demos = load_demonstrations(args.demos)
    start = time.perf_counter()
    if args.components is None:
        model = ProMP(args.n_basis, width=args.width, prior_strength=args.prior_strength).fit(demos)
    else:
        context = _parse_dims(args.context_dims) if args.context_dims else None
        model = ProMPMixture(_parse_components(args.components), args.n_basis, width=args.width,
                             prior_strength=args.prior_strength, context_dims=context, seed=args.seed,
                             partition=args.partition).fit(demos)
    elapsed = time.perf_counter() - start
    model.save(args.out)
    if args.plot:
        from kinesym.plots.promp import plot_promp

        plot_promp(model, demos, path=args.plot, title=f"{args.demos}: {len(demos)} demonstrations")
    console.print(f"promp fit: {len(demos)} demos, {model.n_dims_} dims, K={model.n_basis}, "
                  f"duration {model.duration_mean_:.3g} ± {model.duration_std_:.2g} s -> {args.out}")
    emit_json({"demos": str(args.demos), "out": str(args.out), "n_demos": model.n_demos_,
               "n_dims": model.n_dims_, "n_basis": model.n_basis, "dim_names": list(model.dim_names_),
               "duration_mean_s": model.duration_mean_, "duration_std_s": model.duration_std_,
               "fit_ms": 1e3 * elapsed, "plot": args.plot, **_mixture_summary(model)})
    return 0


def _parse_components(token: str) -> int | str:
    if token.strip().lower() == "auto":
        return "auto"
    try:
        return int(token)
    except ValueError:
        raise InvalidParameterError(f"--components must be an integer >= 1 or 'auto', got {token!r}") from None


def _mixture_summary(model: ProMP | ProMPMixture) -> dict[str, object]:
    """JSON fields telling which kind of model this is (and a mixture's components)."""
    if not isinstance(model, ProMPMixture):
        return {"model_kind": "promp"}
    return {"model_kind": "promp-mixture", "n_components": model.n_components_,
            "gating": model.gating_.tolist(), "selection": getattr(model, "selection_", None),
            "partition": model.partition, "gated_by_context": getattr(model, "gate_", None) is not None}


def _parse_dims(tokens: list[str]) -> list[int | str]:
    dims: list[int | str] = []
    for token in tokens:
        for part in token.split(","):
            part = part.strip()
            if part:
                dims.append(int(part) if part.lstrip("-").isdigit() else part)
    return dims


def _condition(args: argparse.Namespace) -> int:
    model = load_motion_model(args.model)
    demos = load_demonstrations(args.demos) if args.plot and args.demos else None  # every input before any output
    dims = _parse_dims(args.dims)
    idx = model.dim_index(dims)
    if args.n_steps < 2:
        raise ConditioningError(f"--n-steps must be >= 2, got {args.n_steps}")
    values = np.asarray(args.values, dtype=float)
    phases = np.asarray(args.phases, dtype=float)
    if args.context:
        post = model.condition_context(values, idx, noise=args.noise)
    else:
        if values.shape[0] == phases.shape[0] * idx.shape[0] and values.shape[0] != idx.shape[0]:
            values = values.reshape(phases.shape[0], idx.shape[0])
        post = model.condition(idx, values, phases=phases, noise=args.noise)
    z = np.linspace(0.0, 1.0, args.n_steps)
    mean, std = post.mean_trajectory(z), post.std_trajectory(z)
    names = list(model.dim_names_)
    header = ["phase", "time_s", *(f"{n}_mean" for n in names), *(f"{n}_std" for n in names)]
    table = np.column_stack([z, z * model.duration_mean_, mean, std])
    lines = [",".join(header)] + [",".join(f"{v:.9g}" for v in row) for row in table]
    atomic_write_text(args.out, "\n".join(lines) + "\n")
    if args.plot:
        from kinesym.plots.promp import plot_promp

        obs = None
        if not args.context:
            vals = np.broadcast_to(values, (phases.shape[0], idx.shape[0]))
            obs = {int(d): (phases, vals[:, j]) for j, d in enumerate(idx)}
        plot_promp(model, demos, post, path=args.plot, observations=obs,
                   title=f"{args.model} conditioned on {', '.join(names[d] for d in idx)}")
    console.print(f"promp condition: {len(idx)} dims observed -> {args.out} ({args.n_steps} rows)")
    emit_json({"model": str(args.model), "out": str(args.out), "dims": [names[d] for d in idx],
               "mode": "context" if args.context else "trajectory", "n_steps": args.n_steps,
               "duration_mean_s": model.duration_mean_, "plot": args.plot,
               "final_mean": dict(zip(names, mean[-1].tolist(), strict=True)),
               "final_std": dict(zip(names, std[-1].tolist(), strict=True)), **_mixture_summary(post)})
    return 0
