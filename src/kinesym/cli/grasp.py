"""``kinesym grasp``: plan a two-finger grasp on a contour CSV or a mask image."""

from __future__ import annotations

import argparse
import math

from kinesym.cli._common import console, emit_json
from kinesym.grasp.contour import load_contour
from kinesym.grasp.efd import DEFAULT_ORDER, fit_efd
from kinesym.grasp.planner import DEFAULT_THRESHOLD, plan_grasp


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "grasp",
        help="plan a two-finger grasp on a contour (CSV of x,y rows) or a mask image",
        description="Fit an EFD model to the contour (a mask's largest outer contour) and choose "
        "a force-closure contact pair (paper Algorithm 1 + Nguyen friction-cone test).",
    )
    parser.add_argument("contour", metavar="CONTOUR.csv|MASK.png", help="x,y CSV or a binary mask image")
    parser.add_argument("--order", type=int, default=DEFAULT_ORDER, help=f"EFD harmonics (default {DEFAULT_ORDER})")
    parser.add_argument("--friction", type=float, default=0.5, help="Coulomb friction μ (default 0.5)")
    parser.add_argument("--max-width", type=float, default=None, help="largest gripper opening, contour units")
    parser.add_argument("--min-width", type=float, default=0.0, help="smallest gripper opening (default 0)")
    parser.add_argument("--n-samples", type=int, default=200, help="model points M (default 200)")
    parser.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD,
                        help=f"largest antipodality cost A²+(π−B)², rad² (default {DEFAULT_THRESHOLD})")
    parser.add_argument("--ranking", choices=("width", "curvature"), default="width",
                        help="candidate order: curvature-sign phases then narrowest (default), or the "
                        "paper's literal descending summed curvature")
    parser.add_argument("--no-force-closure", action="store_true",
                        help="accept pairs that are not force-closure (needed when --friction 0)")
    parser.add_argument("--y-down", action="store_true", help="plot a CSV contour in image coordinates")
    parser.add_argument("--json", action="store_true", help="print the grasp as one JSON line on stdout")
    parser.add_argument("--plot", metavar="PNG", default=None, help="write a figure of the grasp")
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    points, image_coords = load_contour(args.contour)
    model = fit_efd(points, args.order)
    pair = plan_grasp(
        points, n_samples=args.n_samples, friction=args.friction, max_width=args.max_width,
        min_width=args.min_width, threshold=args.threshold, ranking=args.ranking,
        require_force_closure=not args.no_force_closure, efd=model,
    )
    if args.plot:
        from kinesym.plots.grasp import plot_grasp

        plot_grasp(points, model, pair, args.friction, args.plot, y_down=image_coords or args.y_down,
                   title=f"{args.contour} (order {model.order}, μ = {args.friction:g})")
    console.print(
        f"grasp: p1=({pair.p1[0]:.4g}, {pair.p1[1]:.4g}) p2=({pair.p2[0]:.4g}, {pair.p2[1]:.4g}) "
        f"width={pair.width:.4g} cost={pair.score:.4f} rad² force_closure={pair.force_closure} "
        f"margin={math.degrees(pair.margin_rad):.1f}°",
        soft_wrap=True,
    )
    if args.json:
        emit_json({"contour": str(args.contour), "n_points": int(points.shape[0]), "order": model.order,
                   "friction": args.friction, "image_coords": image_coords, "grasp": pair.to_dict(),
                   "plot": args.plot})
    return 0
