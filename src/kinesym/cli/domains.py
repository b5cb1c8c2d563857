"""``kinesym domains render``: draw a state of an option domain."""

from __future__ import annotations

import argparse

from kinesym.cli._common import add_seed, emit_json
from kinesym.cli.symbols import os_errors_as_kinesym
from kinesym.errors import InvalidParameterError
from kinesym.pipeline.domains import DOMAINS, make_domain


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("domains", help="option domains for symbol learning")
    sub = parser.add_subparsers(dest="domains_command", metavar="ACTION")
    render = sub.add_parser("render", help="draw a state (the start, or after random options)")
    render.add_argument("--domain", required=True, choices=sorted(DOMAINS))
    render.add_argument("--out", required=True, help="image file (.png, .svg)")
    render.add_argument("--steps", type=int, default=0, help="random available options to run first")
    add_seed(render)
    render.set_defaults(handler=os_errors_as_kinesym(_render), output_kinds={"out": "figure"})
    parser.set_defaults(handler=lambda args: (parser.print_help(), 2)[1])


def _render(args: argparse.Namespace) -> int:
    import numpy as np

    from kinesym.plots.domains import render_domain

    if args.steps < 0:
        raise InvalidParameterError(f"--steps must be >= 0, got {args.steps}")
    domain = make_domain(args.domain)
    domain.reset(args.seed)
    rng = np.random.default_rng(args.seed)
    for _ in range(args.steps):
        avail = np.flatnonzero(domain.available())
        if domain.done or avail.size == 0:
            break
        domain.step(int(rng.choice(avail)))
    render_domain(domain, args.out)
    emit_json({"domain": args.domain, "seed": args.seed, "steps": args.steps, "out": args.out,
               "state": domain.state.tolist()})
    return 0
