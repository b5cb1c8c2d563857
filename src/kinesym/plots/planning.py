"""The abstract plan / policy graph: abstract states as nodes, operator outcomes as edges."""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Sequence

from kinesym.planning import value_iteration
from kinesym.planning.planner import _classical
from kinesym.planning.space import successor
from kinesym.plots._common import new_figure, save_figure
from kinesym.types import Operator, PlanningProblem


def plan_graph(
    problem: PlanningProblem,
    planner: str = "vi",
    plan: Sequence[Operator] | None = None,
    max_nodes: int = 40,
) -> tuple[list[tuple[int, frozenset[str]]], list[tuple[int, int, str, float]]]:
    """Nodes ``(depth, state)`` and edges ``(src, dst, operator, probability)`` of the plan graph.

    For ``"vi"`` the policy is unrolled from the start (a node per abstract state); for a
    classical planner (or a given ``plan``) every outcome of each planned step is drawn and
    the planned one is continued.
    """
    nodes: list[tuple[int, frozenset[str]]] = []
    index: dict[object, int] = {}
    edges: list[tuple[int, int, str, float]] = []
    if plan is None and planner != "vi":
        found = _classical(planner)(problem, problem.init)
        plan = [problem.operators[a.operator] for a in found.actions]
    policy = value_iteration.solve(problem) if plan is None else None

    def node(key: object, depth: int, state: frozenset[str]) -> tuple[int, bool]:
        if key in index:
            return index[key], False
        index[key] = len(nodes)
        nodes.append((depth, state))
        return index[key], True

    start, _ = node(problem.init if policy else (0, problem.init), 0, frozenset(problem.init))
    queue = deque([(start, frozenset(problem.init), 0)])
    while queue and len(nodes) < max_nodes:
        i, x, depth = queue.popleft()
        if problem.goal <= x:
            continue
        op = (
            policy.operator_for(problem, x)
            if policy
            else (plan[depth] if depth < len(plan) else None)
        )
        if op is None or not op.precondition <= x:
            continue
        for out in op.outcomes:
            y = successor(x, out.add, out.delete - out.add)
            j, new = node(y if policy else (depth + 1, y), depth + 1, y)
            edges.append((i, j, op.name, out.probability))
            if new:
                queue.append((j, y, depth + 1))
    return nodes, edges


def plot_plan_graph(
    problem: PlanningProblem,
    path: str | os.PathLike[str],
    planner: str = "vi",
    plan: Sequence[Operator] | None = None,
    max_nodes: int = 40,
) -> None:
    """Draw :func:`plan_graph` left to right by depth; goal states in green, the start in blue."""
    nodes, edges = plan_graph(problem, planner, plan, max_nodes)
    layers: dict[int, list[int]] = {}
    for k, (depth, _) in enumerate(nodes):
        layers.setdefault(depth, []).append(k)
    pos = {k: (d, -r + (len(ks) - 1) / 2) for d, ks in layers.items() for r, k in enumerate(ks)}
    width = max(6.0, 1.6 * (len(layers) + 1))
    height = max(3.0, 1.0 * max(len(ks) for ks in layers.values()) + 1)
    fig, ax = new_figure(figsize=(width, height))
    for i, j, name, p in edges:
        (x0, y0), (x1, y1) = pos[i], pos[j]
        ax.annotate(
            "",
            xy=(x1, y1),
            xytext=(x0, y0),
            arrowprops={
                "arrowstyle": "->",
                "color": "0.4",
                "lw": 0.5 + 2 * p,
                "shrinkA": 12,
                "shrinkB": 12,
            },
        )
        ax.text(
            (x0 + x1) / 2,
            (y0 + y1) / 2 + 0.12,
            f"{name}\np={p:.2f}",
            fontsize=6,
            ha="center",
            va="bottom",
        )
    for k, (_, state) in enumerate(nodes):
        color = "tab:green" if problem.goal <= state else ("tab:blue" if k == 0 else "0.85")
        ax.scatter(*pos[k], s=300, color=color, edgecolor="k", zorder=3)
        ax.text(*pos[k], str(k), ha="center", va="center", fontsize=7, zorder=4)
    ax.set_title(
        f"{problem.name}: {'policy' if plan is None and planner == 'vi' else 'plan'} graph "
        f"({len(nodes)} abstract states; goal {', '.join(sorted(problem.goal))})",
        fontsize=8,
    )
    ys = [y for _, y in pos.values()]
    ax.set_xlim(-0.5, max(layers) + 0.5)
    ax.set_ylim(min(ys) - 0.8, max(ys) + 0.8)
    ax.set_axis_off()
    save_figure(fig, path)
