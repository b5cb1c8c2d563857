"""Two-finger grasp selection on an EFD model: the paper's Algorithm 1 with correct physics.

What the paper's Algorithm 1 does, read literally (§II-A): sample the model, rank every
contact pair by the summed curvature ``α = κ1 + κ2`` of its points (positive α first, then
negative), score each pair with ``β = A² + (π − B)²`` where A and B are the angles between
each contact's normal and the line ``P1 − P2``, and return the first pair whose score
passes a threshold. Its "Perform Force Closure" is therefore an *antipodality* test; the
score is a cost (0 for perfectly opposed normals), so "passes" means *below* the threshold.

The physics, stated correctly:

* With outward normals and ``u = (p2 − p1)/|p2 − p1|``, ``A`` is the angle θ1 between the
  inward normal −n1 and u, and ``π − B`` is the angle θ2 between −n2 and −u; hence
  ``β = θ1² + θ2²`` — the sum of squared angles between the squeeze line and the inward normals.
* Two *frictionless* point contacts can never be force-closure: each only pushes along its
  normal, and planar force closure with frictionless contacts needs at least four of them
  (Markenscoff, Ni & Papadimitriou 1990). The paper's "pair of frictionless contact points"
  passing a force-closure test is therefore impossible; with ``friction=0`` this planner
  reports ``force_closure=False`` and raises :class:`NoGraspFound` unless
  ``require_force_closure=False``.
* With Coulomb friction μ, two contacts are force-closure iff the segment joining them lies
  strictly inside both friction cones of half-angle ``atan μ`` (Nguyen 1988, "Constructing
  force-closure grasps"): ``max(θ1, θ2) < atan μ``. The pair's margin ``atan μ − max(θ1, θ2)``
  (radians) is reported; positive iff force-closure.
* ``threshold`` bounds β (rad²). ``β ≤ threshold`` limits the misalignment of *both*
  fingers; ``sqrt(threshold / 2)`` is the per-finger angle when both are equal. Since
  ``max θ ≤ sqrt(β)``, any ``threshold ≤ atan(μ)²`` already implies force closure.

Ranking — where this planner departs from the literal reading, and why. On the EFD of a
pixel contour the straight sides of a box carry curvature *ripple* (|κ|·R up to ~1 at
order 20, R the equivalent radius) while corners carry the largest curvature of all, so
ranking by summed curvature picks corner-to-corner diagonals: the widest pair, and an
unstable one for a squeezing parallel gripper (a local *maximum* of the object's width:
w″ = ρ1 + ρ2 − w < 0 with ρ the radii of curvature). The default ``ranking="width"`` keeps
curvature for what eq. 3 of the paper uses it for — its *sign* — and orders pairs:

1. phase 1: pairs whose *regional* summed curvature ᾱ = κ̄1 + κ̄2 ≥ 0 (convex or flat);
   phase 2: the rest (concave). κ̄ is the normal's turning angle over one wavelength of the
   highest harmonic divided by the arc length there, which averages the ripple out;
2. within the first phase that has a qualifying pair: the narrowest pair (a width minimum,
   the stable squeeze; long boxes are taken across their short side), with near-ties (within
   ``width_tolerance``) decided by the lowest β.

``ranking="curvature"`` is the literal Algorithm 1 (descending α of the point curvatures,
first pair under the threshold) for comparison.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from kinesym.errors import ContourError, InvalidParameterError, NoGraspFound
from kinesym.grasp.contour import as_contour, self_crossings
from kinesym.grasp.efd import DEFAULT_ORDER, EFD, fit_validated
from kinesym.types import GraspPair

#: Default bound on Algorithm 1's cost β = A² + (π − B)², rad² (≈ 12.8° per finger if equal).
DEFAULT_THRESHOLD = 0.1
#: Default relative band of widths treated as equally narrow before β decides.
DEFAULT_WIDTH_TOLERANCE = 0.05
MAX_SAMPLES = 2000


def plan_grasp(
    contour: object,
    *,
    order: int = DEFAULT_ORDER,
    n_samples: int = 200,
    friction: float = 0.5,
    max_width: float | None = None,
    min_width: float = 0.0,
    threshold: float = DEFAULT_THRESHOLD,
    require_force_closure: bool = True,
    ranking: Literal["width", "curvature"] = "width",
    width_tolerance: float = DEFAULT_WIDTH_TOLERANCE,
    efd: EFD | None = None,
) -> GraspPair:
    """Choose a two-finger contact pair on a contour (paper Algorithm 1 + Nguyen 1988 test).

    Parameters
    ----------
    contour : array_like, shape (N, 2) or (N, 1, 2)
        Object outline in any planar frame (e.g. OpenCV pixels, y down); see
        :func:`kinesym.grasp.contour.as_contour`.
    order : int
        EFD harmonics (default 20).
    n_samples : int
        M, the number of model points ``t_k = k / M`` considered as contacts (8..2000).
    friction : float
        Coulomb coefficient μ ≥ 0 at the fingers.
    max_width, min_width : float
        Gripper opening limits in contour units; ``max_width=None`` means no upper limit.
    threshold : float
        Largest accepted cost β = A² + (π − B)², rad² (see the module notes).
    require_force_closure : bool
        Accept only force-closure pairs (always impossible when ``friction == 0``).
    ranking : {"width", "curvature"}
        Candidate order: curvature-sign phases then narrowest (default), or the paper's
        literal descending summed curvature.
    width_tolerance : float
        Relative width band within which the lowest β wins (``ranking="width"``).
    efd : EFD, optional
        A model already fitted to ``contour`` (skips the fit; ``order`` is then ignored).

    Returns
    -------
    GraspPair
        Contacts, outward normals, parameters, curvatures, β as ``score``, the force-closure
        verdict, its margin in radians and the width — in the contour's own coordinates.

    Raises
    ------
    ContourError
        Degenerate or self-intersecting contour.
    InvalidParameterError
        A parameter out of range.
    NoGraspFound
        No pair satisfies the width limits, the threshold and (if required) force closure.
    """
    m = _check_params(n_samples, friction, max_width, min_width, threshold, ranking, width_tolerance)
    pts = as_contour(contour)
    model = fit_validated(pts, order) if efd is None else efd
    t = np.arange(m) / m
    p, tangents, normals, kappa = model.frame(t)
    valid = np.isfinite(normals).all(axis=1) & np.isfinite(kappa)
    valid &= ~_loop_samples(p, pts)

    # --- every pair at once: (M, M) arrays, row i = first contact, column j = second.
    # With G[i, j] = n_i · p_j:  (−n_i) · (p_j − p_i) = G_ii − G_ij  and  n_j · (p_j − p_i) = G_jj − G_ji.
    q = p - model.locus  # centred, so the Gram-matrix width below does not cancel digits
    gram = q @ q.T
    sq = np.diag(gram)
    width = np.sqrt(np.maximum(sq[:, None] + sq[None, :] - 2.0 * gram, 0.0))
    pair_ok = np.triu(valid[:, None] & valid[None, :], k=1) & (width > 0)
    g = normals @ q.T
    gd = np.diag(g)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos1 = (gd[:, None] - g) / width  # cos θ1, θ1 = ∠(−n_i, u_ij)
        cos2 = (gd[None, :] - g.T) / width  # cos θ2, θ2 = ∠(−n_j, −u_ij)
    theta1 = np.arccos(np.clip(cos1, -1.0, 1.0))
    theta2 = np.arccos(np.clip(cos2, -1.0, 1.0))
    cost = theta1**2 + theta2**2  # = A² + (π − B)², Algorithm 1 line 10
    margin = math.atan(friction) - np.maximum(theta1, theta2)  # Nguyen 1988
    force_closure = margin > 0

    upper = math.inf if max_width is None else max_width
    ok = pair_ok & (width >= min_width) & (width <= upper) & (cost <= threshold)
    if require_force_closure:
        ok &= force_closure
    if not ok.any():
        raise NoGraspFound(_no_grasp_message(friction, require_force_closure, min_width, upper, threshold, pair_ok))

    if ranking == "curvature":
        rows, cols = np.nonzero(ok)
        k = np.argmax(kappa[rows] + kappa[cols])  # descending α = κ1 + κ2: Algorithm 1 lines 1–5
        best = rows[k] * m + cols[k]
    else:
        region = _regional_curvature(p, tangents, model.orientation, model.order)
        convex = (region[:, None] + region[None, :]) >= 0
        finite_cost = np.where(np.isfinite(cost), cost, np.inf)
        # discrete antipodal pairs: local minima of β over the (i, j) grid, i.e. critical points
        # of the width along the squeeze line, not merely short chords with tolerable misalignment
        antipodal = ok & (finite_cost <= _window3(finite_cost, np.minimum))
        ok = antipodal if antipodal.any() else ok
        phase = ok & convex if (ok & convex).any() else ok
        narrowest = width[phase].min()
        band = phase & (width <= narrowest * (1.0 + width_tolerance))
        # near-ties: the smallest worst-case β when either contact slips by one sample
        robust = _window3(finite_cost, np.maximum)
        best = np.flatnonzero(band)[np.argmin(robust[band])]
    i, j = divmod(int(best), m)
    return GraspPair(
        i=i, j=j, p1=p[i].copy(), p2=p[j].copy(), n1=normals[i].copy(), n2=normals[j].copy(),
        t1=float(t[i]), t2=float(t[j]), curvature1=float(kappa[i]), curvature2=float(kappa[j]),
        score=float(cost[i, j]), force_closure=bool(force_closure[i, j]),
        margin_rad=float(margin[i, j]), width=float(width[i, j]),
    )


def _window3(values: np.ndarray, op: np.ufunc) -> np.ndarray:
    """``op`` (np.minimum / np.maximum) over each entry's circular 3 × 3 neighbourhood, shape (M, M).

    Rows and columns are sample indices on a closed contour, hence the wrap-around.
    """
    c = np.pad(values, 1, mode="wrap")
    rows = op(op(c[:-2], c[1:-1]), c[2:])
    return op(op(rows[:, :-2], rows[:, 1:-1]), rows[:, 2:])


def _regional_curvature(p: np.ndarray, tangents: np.ndarray, orientation: int, order: int) -> np.ndarray:
    """Mean signed curvature over ±½ wavelength of the top harmonic around each sample, shape (M,).

    Turning angle of the tangent across the window divided by the polyline length there;
    positive where convex (same sign convention as :meth:`EFD.curvature`).
    """
    m = p.shape[0]
    h = max(1, math.ceil(m / (2 * order)))
    nxt = np.roll(tangents, -1, axis=0)
    turn = np.arctan2(tangents[:, 0] * nxt[:, 1] - tangents[:, 1] * nxt[:, 0], np.sum(tangents * nxt, axis=1))
    step = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    kernel = np.ones(2 * h)
    # windowed sums over steps k−h .. k+h−1, circularly
    turn_w = np.convolve(np.concatenate([turn[-h:], turn, turn[: h - 1]]), kernel, mode="valid")
    step_w = np.convolve(np.concatenate([step[-h:], step, step[: h - 1]]), kernel, mode="valid")
    with np.errstate(invalid="ignore", divide="ignore"):
        return orientation * np.nan_to_num(turn_w[:m] / step_w[:m])


def _loop_samples(p: np.ndarray, contour: np.ndarray) -> np.ndarray:
    """Samples on small loops of the model, shape (M,) bool; raises if the contour itself crosses.

    A crossing of the sampled model that the input polygon does not have comes from a
    feature thinner than the model resolves (a one-pixel protrusion traced out and back):
    its shorter arc is a spurious loop with flipped normals, so those samples are excluded.
    """
    m = p.shape[0]
    excluded = np.zeros(m, dtype=bool)
    crossings = self_crossings(p)
    if crossings.shape[0] == 0:
        return excluded
    raw = self_crossings(contour)
    if raw.shape[0]:
        a, b = raw[0]
        raise ContourError(f"contour is self-intersecting: edges {a} and {b} cross")
    for i, j in crossings:
        arc = np.arange(i + 1, j + 1)
        if 2 * arc.size > m:
            arc = np.setdiff1d(np.arange(m), arc)
        excluded[arc] = True
    return excluded


def _check_params(
    n_samples: int, friction: float, max_width: float | None, min_width: float,
    threshold: float, ranking: str, width_tolerance: float,
) -> int:
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or not 8 <= n_samples <= MAX_SAMPLES:
        raise InvalidParameterError(f"n_samples must be an integer in 8..{MAX_SAMPLES}, got {n_samples!r}")
    if not (isinstance(friction, int | float) and math.isfinite(friction) and friction >= 0):
        raise InvalidParameterError(f"friction must be a finite number >= 0, got {friction!r}")
    if not (math.isfinite(min_width) and min_width >= 0):
        raise InvalidParameterError(f"min_width must be finite and >= 0, got {min_width!r}")
    if max_width is not None and not (max_width > 0 and max_width >= min_width):
        raise InvalidParameterError(f"max_width must be > 0 and >= min_width ({min_width}), got {max_width!r}")
    if not (math.isfinite(threshold) and threshold > 0):
        raise InvalidParameterError(f"threshold must be a finite number > 0 (rad²), got {threshold!r}")
    if ranking not in ("width", "curvature"):
        raise InvalidParameterError(f"ranking must be 'width' or 'curvature', got {ranking!r}")
    if not (math.isfinite(width_tolerance) and width_tolerance >= 0):
        raise InvalidParameterError(f"width_tolerance must be finite and >= 0, got {width_tolerance!r}")
    return int(n_samples)


def _no_grasp_message(
    friction: float, require_fc: bool, min_width: float, max_width: float, threshold: float, pair_ok: np.ndarray
) -> str:
    if require_fc and friction == 0:
        return ("no force-closure pair: two frictionless contacts are never force-closure "
                "(use friction > 0, or require_force_closure=False for the best antipodal pair)")
    return (f"no contact pair with width in [{min_width:g}, {max_width:g}], antipodality cost <= "
            f"{threshold:g} rad²{' and force closure at friction ' + format(friction, 'g') if require_fc else ''} "
            f"among {int(pair_ok.sum())} candidate pairs")
