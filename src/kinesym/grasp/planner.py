"""Two-finger grasp selection on an EFD model: the paper's Algorithm 1 with correct physics.

What the paper's Algorithm 1 does, read literally (§II-A): sample the model, rank every
contact pair by the summed curvature ``α = κ1 + κ2`` of its points (positive α first, then
negative), score each pair with ``β = A² + (π − B)²`` where A and B are the angles between
each contact's normal and the line ``P1 − P2``, and return the first pair whose score
passes a threshold. The paper prints A and B as dot products of unit vectors; the π in
``(π − B)`` only makes sense for angles, so A and B are taken as their arccos (as the issue
states). Its "Perform Force Closure" is therefore an *antipodality* test; β is a cost (0 for
perfectly opposed normals), so the paper's "if β above threshold return" is read as *below*.

The physics, stated correctly:

* With outward normals and ``u = (p2 − p1)/|p2 − p1|``, ``A`` is the angle θ1 between the
  inward normal −n1 and u, and ``π − B`` is the angle θ2 between −n2 and −u; hence
  ``β = θ1² + θ2²`` — the sum of squared angles between the squeeze line and the inward normals.
* Two *frictionless* point contacts can never be force-closure: each only pushes along its
  normal, and planar force closure with frictionless contacts needs at least four of them
  (Mishra, Schwartz & Sharir 1987; Markenscoff, Ni & Papadimitriou 1990). The paper's "pair
  of frictionless contact points" passing a force-closure test is therefore impossible; with
  ``friction=0`` this planner raises :class:`NoGraspFound` saying so, or, with
  ``require_force_closure=False``, returns Algorithm 1's best antipodal pair with
  ``force_closure=False``.
* With Coulomb friction μ, two contacts are force-closure iff the segment joining them lies
  strictly inside both friction cones of half-angle ``atan μ`` (Nguyen 1988, "Constructing
  force-closure grasps"): ``max(θ1, θ2) < atan μ``. The pair's margin ``atan μ − max(θ1, θ2)``
  (radians) is reported: how far either squeeze direction may tilt before a finger slips.
* ``threshold`` is the largest accepted β (rad²), Algorithm 1's acceptance test. It bounds
  the misalignment of *both* fingers together; ``sqrt(threshold / 2)`` is the per-finger
  angle when both are equal (default 0.1 rad²: 12.8°). Since ``max θ ≤ sqrt(β)``, a
  threshold ≤ ``atan(μ)²`` alone already implies force closure (up to the cone's boundary).

Ranking — where this planner departs from the literal reading, and why. On the EFD of a
pixel contour the straight sides of a box carry curvature *ripple* (|κ|·R up to ~1 at
order 20, R the equivalent radius) while corners carry the largest curvature of all, so
ranking by summed curvature picks corner-to-corner diagonals: the widest pair, and an
unstable one for a squeezing parallel gripper (a local *maximum* of the object's width:
w″ = ρ1 + ρ2 − w < 0 with ρ the radii of curvature). The default ``ranking="width"`` keeps
curvature for what eq. 3 of the paper uses it for — its *sign* — and chooses, among the pairs
that pass the width limits, the threshold and (by default) force closure:

1. the antipodal pairs: local minima over the circular (i, j) sample grid (or values below
   ``ANTIPODAL_TOL``) of β evaluated with normals averaged over one wavelength of the
   highest harmonic. These are the critical points of the width along the squeeze line —
   not merely short chords whose misalignment happens to be tolerable (an ellipse's
   off-axis chords), nor chords that look antipodal only because the model's ripple on
   pixel steps tilts the normals (a 20–40 px disc);
2. Algorithm 1's phases: pairs whose *regional* summed curvature ᾱ = κ̄1 + κ̄2 ≥ 0 (convex
   or flat) first, concave ones only if there are none. κ̄ is the tangent's turning angle
   over one wavelength of the highest harmonic divided by the arc length there, which
   averages the ripple out;
3. the narrowest of those (the width minimum is the stable squeeze; long boxes are taken
   across their short side), near-ties within ``width_tolerance`` going to the smallest
   worst-case β when either contact slips by one sample (keeps fingers off corners).

``ranking="curvature"`` is the literal Algorithm 1 (descending α of the point curvatures,
first pair under the threshold) for comparison.
"""

from __future__ import annotations

import math
import numbers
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
#: β (with wavelength-averaged normals) under which a pair counts as antipodal even when it is
#: not a strict grid minimum (a flat-bottomed or gently sloping valley of β), rad² (≈ 4° per finger).
ANTIPODAL_TOL = 0.01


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
        ``"width"`` (default): antipodal local minima of β, convex/flat before concave, then
        the narrowest (module notes); ``"curvature"``: the paper's literal descending summed
        curvature, first pair under the threshold.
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
        Degenerate or self-intersecting contour. (A loop that only the *model* makes, from a
        feature thinner than order k resolves, is handled instead: its samples are excluded.)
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
    # With G[i, j] = n_i · q_j:  (−n_i) · (q_j − q_i) = G_ii − G_ij  and  n_j · (q_j − q_i) = G_jj − G_ji,
    # so D = diag(G) − G holds width · cos θ1 at (i, j) and width · cos θ2 at (j, i).
    q = p - model.locus  # centred, so the Gram-matrix width below does not cancel digits
    width = _pair_widths(q)
    dots = _dot_table(normals, q)
    upper = math.inf if max_width is None else max_width
    cos_cone = math.cos(math.atan(friction))  # force closure: both θ < atan μ (Nguyen 1988)
    cos_beta = math.cos(min(math.sqrt(threshold), math.pi))  # β <= threshold needs both θ <= √threshold
    rows, cols = _candidate_pairs(dots, width, valid, cos_cone if require_force_closure else -math.inf, cos_beta)
    w_ok = width[rows, cols]
    keep = (w_ok >= min_width) & (w_ok <= upper)
    rows, cols, w_ok = rows[keep], cols[keep], w_ok[keep]
    # clipped to [−1, 1]: rounding past 1 would fake θ < atan 0 = 0, i.e. frictionless closure
    cos1 = np.clip(dots[rows, cols] / w_ok, -1.0, 1.0)  # cos θ1, θ1 = ∠(−n_i, u_ij)
    cos2 = np.clip(dots[cols, rows] / w_ok, -1.0, 1.0)  # cos θ2, θ2 = ∠(−n_j, −u_ij)
    keep = np.minimum(cos1, cos2) >= cos_beta
    if require_force_closure:
        keep &= np.minimum(cos1, cos2) > cos_cone
    rows, cols, cos1, cos2 = rows[keep], cols[keep], cos1[keep], cos2[keep]
    beta = _angle(cos1) ** 2 + _angle(cos2) ** 2  # β = A² + (π − B)², Alg. 1 l. 10
    below = beta <= threshold
    rows, cols, cos1, cos2, beta = rows[below], cols[below], cos1[below], cos2[below], beta[below]
    if rows.size == 0:
        pair_ok = np.triu(valid[:, None] & valid[None, :], k=1) & (width > 0)
        raise NoGraspFound(_no_grasp_message(friction, require_force_closure, min_width, upper, threshold, pair_ok))

    if ranking == "curvature":
        k = int(np.argmax(kappa[rows] + kappa[cols]))  # descending α = κ1 + κ2: Algorithm 1 lines 1–5
    else:
        k = _rank_by_width(rows, cols, beta, width, dots, q, normals, tangents, model, width_tolerance)
    i, j = int(rows[k]), int(cols[k])
    worst = min(float(cos1[k]), float(cos2[k]))
    margin = math.atan(friction) - float(_angle(worst))  # Nguyen 1988 margin
    return GraspPair(
        i=i, j=j, p1=p[i].copy(), p2=p[j].copy(), n1=normals[i].copy(), n2=normals[j].copy(),
        t1=float(t[i]), t2=float(t[j]), curvature1=float(kappa[i]), curvature2=float(kappa[j]),
        score=float(beta[k]), force_closure=bool(worst > cos_cone),
        margin_rad=margin, width=float(width[i, j]),
    )


def _pair_widths(q: np.ndarray) -> np.ndarray:
    """Distances ``|q_i − q_j|`` of every pair of points (M, 2) from the Gram matrix, shape (M, M)."""
    w = q @ q.T
    sq = w.diagonal().copy()
    w *= -2.0
    w += sq[:, None]
    w += sq[None, :]
    np.maximum(w, 0.0, out=w)
    return np.sqrt(w, out=w)


def _dot_table(normals: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``D[i, j] = n_i · (q_i − q_j) = G_ii − G_ij`` with ``G = normals @ q.T``, shape (M, M)."""
    d = normals @ q.T
    gd = d.diagonal().copy()
    return np.subtract(gd[:, None], d, out=d)


def _candidate_pairs(dots: np.ndarray, width: np.ndarray, valid: np.ndarray, cos_cone: float,
                     cos_beta: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs i < j of valid samples, apart, whose both cosines may pass the cone and β tests.

    A prefilter on ``width · cos`` over the whole grid (no division there): both cosines of
    (i, j) are ``D_ij / w`` and ``D_ji / w``, so one comparison table and its transpose
    decide. The exact (clipped) tests run afterwards on the survivors only.
    """
    bound = max(cos_cone, cos_beta)
    if bound >= 1.0:  # frictionless contacts are never force-closure
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    if bound > -1.0:
        ok = dots > bound * width if bound == cos_cone else dots >= bound * width
        ok &= ok.T
        rows, cols = np.nonzero(ok)
    else:
        rows, cols = np.nonzero(np.ones_like(width, dtype=bool))
    keep = (rows < cols) & valid[rows] & valid[cols]
    rows, cols = rows[keep], cols[keep]
    keep = width[rows, cols] > 0
    return rows[keep], cols[keep]


def _angle(cos: np.ndarray) -> np.ndarray:
    """arccos with the argument clipped to [−1, 1] (rounding can push |cos| past 1)."""
    return np.arccos(np.clip(cos, -1.0, 1.0))


def _rank_by_width(
    rows: np.ndarray, cols: np.ndarray, beta: np.ndarray, width: np.ndarray, dots: np.ndarray, q: np.ndarray,
    normals: np.ndarray, tangents: np.ndarray, model: EFD, width_tolerance: float,
) -> int:
    """Index into (rows, cols) of the ``ranking="width"`` choice (steps 1–3 of the module notes).

    ``beta`` holds β of the qualifying pairs (rows, cols); ``width`` is the full (M, M) table
    and ``dots`` the (M, M) table of :func:`_dot_table` for the model's normals.
    """
    m = width.shape[0]
    h = max(1, math.ceil(m / (2 * model.order)))  # half a wavelength of the top harmonic, samples
    # 1. discrete antipodal pairs: local minima over the circular (i, j) grid of β evaluated with
    #    normals averaged over one top-harmonic wavelength, so ripple on pixel steps cannot fake them
    smooth = _unit(_circular_sum(normals, h))
    r9, c9 = _neighbour_index(rows, cols, 1, m)
    beta_s = _beta(_dot_table(smooth, q), width, r9, c9)  # (9, K); row 4 is the pair itself
    minimum = (beta_s[4] <= beta_s.min(axis=0)) | (beta_s[4] <= ANTIPODAL_TOL)
    pool = minimum if minimum.any() else np.ones_like(minimum)
    # 2. Algorithm 1's phases by the sign of the regional summed curvature
    region = _regional_curvature(q, tangents, model.orientation, h)
    convex = pool & (region[rows] + region[cols] >= 0)
    pool = convex if convex.any() else pool
    # 3. the narrowest; near-ties to the smallest worst-case β when a contact slips one sample
    w = width[rows, cols]
    band = pool & (w <= w[pool].min() * (1.0 + width_tolerance))
    slip = np.full(beta.shape, np.inf)
    slip[band] = _beta(dots, width, r9[:, band], c9[:, band]).max(axis=0)
    return int(np.argmin(slip))


def _neighbour_index(rows: np.ndarray, cols: np.ndarray, h: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Circular grid neighbours (|di|, |dj| <= h) of each (row, col): two arrays of shape ((2h+1)², K)."""
    offsets = np.arange(-h, h + 1)
    di, dj = np.meshgrid(offsets, offsets, indexing="ij")
    return (rows[None, :] + di.reshape(-1, 1)) % m, (cols[None, :] + dj.reshape(-1, 1)) % m


def _beta(dots: np.ndarray, width: np.ndarray, r: np.ndarray, c: np.ndarray) -> np.ndarray:
    """β = θ1² + θ2² for contacts (r, c), any equal shapes; +inf where r = c.

    ``dots`` is the (M, M) table of :func:`_dot_table` for the normals used: ``cos θ1 =
    D_rc / w``, ``cos θ2 = D_cr / w``. Neighbourhoods of candidate pairs overlap, so β is
    evaluated once per distinct pair and read back through flat indices into the (M, M) grid.
    """
    m = dots.shape[0]
    rc = r * m + c
    seen = np.zeros(m * m, dtype=bool)
    seen[rc.ravel()] = True
    u = np.flatnonzero(seen)
    ur, uc = np.divmod(u, m)
    flat = dots.ravel()
    w = width.ravel().take(u)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos1 = flat.take(u) / w
        cos2 = flat.take(uc * m + ur) / w
    beta = _angle(cos1) ** 2 + _angle(cos2) ** 2
    grid = np.empty(m * m)
    grid[u] = np.where(np.isnan(beta), np.inf, beta)
    return grid.take(rc)


def _circular_sum(values: np.ndarray, h: int) -> np.ndarray:
    """Sum of rows k−h .. k+h (circularly) for every k, same shape as ``values``."""
    m = values.shape[0]
    padded = np.concatenate([values[-h:], values, values[:h]])
    csum = np.concatenate([np.zeros((1,) + values.shape[1:]), np.cumsum(padded, axis=0)])
    return csum[2 * h + 1 : 2 * h + 1 + m] - csum[:m]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _regional_curvature(p: np.ndarray, tangents: np.ndarray, orientation: int, h: int) -> np.ndarray:
    """Mean signed curvature over the 2h sample steps around each sample, shape (M,).

    Turning angle of the tangent across the window divided by the polyline length there;
    positive where convex (same sign convention as :meth:`EFD.curvature`).
    """
    nxt = np.roll(tangents, -1, axis=0)
    turn = np.arctan2(tangents[:, 0] * nxt[:, 1] - tangents[:, 1] * nxt[:, 0], np.sum(tangents * nxt, axis=1))
    step = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    # steps k−h .. k+h−1 around sample k
    turn_w = _circular_sum(turn[:, None], h)[:, 0] - np.roll(turn, -h)
    step_w = _circular_sum(step[:, None], h)[:, 0] - np.roll(step, -h)
    with np.errstate(invalid="ignore", divide="ignore"):
        return orientation * np.nan_to_num(turn_w / step_w)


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
    if isinstance(friction, bool) or not (isinstance(friction, numbers.Real) and math.isfinite(friction) and friction >= 0):
        raise InvalidParameterError(f"friction must be a finite number >= 0, got {friction!r}")
    for name, value in (("min_width", min_width), ("max_width", max_width), ("threshold", threshold),
                        ("width_tolerance", width_tolerance)):
        if (value is not None or name != "max_width") and (
            isinstance(value, bool) or not isinstance(value, numbers.Real)
        ):
            raise InvalidParameterError(f"{name} must be a real number, got {value!r}")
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
