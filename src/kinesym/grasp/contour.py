"""Contour input at the grasp boundary: normalisation and the checks that reject bad shapes.

Everything :mod:`kinesym.grasp` accepts as a contour goes through :func:`as_contour`:
OpenCV's ``(N, 1, 2)`` arrays or plain ``(N, 2)`` point lists, closed (last point repeats
the first) or open, either orientation, any rigid placement, pixels (image y down) or
metres. Degenerate input raises :class:`~kinesym.errors.ContourError` naming what is wrong.

Files: :func:`load_contour` reads a CSV of ``x, y`` rows or a mask image, whose largest
outer contour is traced with OpenCV (:func:`contour_from_mask`).

Self-intersection is checked with :func:`self_crossings` on the raw polygon (a crossing is
refused by :func:`as_contour`) and on the sampled EFD model the planner actually uses (see
:mod:`kinesym.grasp.planner`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kinesym.errors import ContourError, ContourFileError
from kinesym.validate import LIMITS
from kinesym.validate.images import check_image_file

#: Fewest distinct points a contour may have.
MIN_POINTS = 5
#: Most points a contour may have (a 4K image's longest plausible outline is ~10⁵).
MAX_POINTS = 1_000_000
#: Largest coordinate magnitude / extent accepted, in the contour's own units.
MAX_EXTENT = 1e6
#: Smallest extent (bounding-box diagonal) accepted, in the contour's own units.
MIN_EXTENT = 1e-6
#: Relative tolerance for "collinear" (singular-value ratio) and "zero area" (area / extent²).
DEGENERACY_RTOL = 1e-9
#: A crossing is refused when the smaller loop it cuts off holds more than this share of the
#: contour's area (a bow-tie, a pentagram, a folded outline); the tiny loops of sensor noise
#: (a zig-zag of a few pixels) stay, since the EFD model smooths them out.
LOOP_RTOL = 0.01


def as_contour(contour: object, *, name: str = "contour") -> np.ndarray:
    """Validate a planar contour and return it as distinct points, shape (N, 2), float.

    Consecutive duplicate points (including a closing point equal to the first) are
    dropped; order, orientation and coordinates are otherwise kept as given.

    Parameters
    ----------
    contour : array_like, shape (N, 2) or (N, 1, 2)
        Contour vertices in order. Closed or open; the closing edge is implied.
    name : str
        Argument name used in error messages.

    Returns
    -------
    ndarray, shape (N', 2)
        The contour without consecutive duplicates, ``N' >= MIN_POINTS``.

    Raises
    ------
    ContourError
        Wrong shape or dtype (complex included), NaN/inf, fewer than 5 distinct points, absurd
        size, collinear points, zero enclosed area, or two edges that cross.
    """
    if np.iscomplexobj(contour):
        raise ContourError(f"{name} holds complex numbers; points must be real (x, y)")
    try:
        pts = np.asarray(contour, dtype=float)
    except (TypeError, ValueError):
        raise ContourError(f"{name} must be a numeric array of (x, y) points") from None
    if pts.ndim == 3 and pts.shape[1:] == (1, 2):
        pts = pts[:, 0, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ContourError(f"{name} must have shape (N, 2) or (N, 1, 2), got {np.shape(contour)}")
    if pts.shape[0] > MAX_POINTS:
        raise ContourError(f"{name} has {pts.shape[0]} points, more than the {MAX_POINTS} accepted")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        raise ContourError(f"{name} has NaN/inf at point {int(np.flatnonzero(bad)[0])}")
    if pts.shape[0]:
        keep = np.any(pts != np.roll(pts, 1, axis=0), axis=1)  # vs the previous point, cyclically
        keep[0] = True
        pts = pts[keep]
        if pts.shape[0] > 1 and np.all(pts[-1] == pts[0]):  # closing point(s) repeating the first
            pts = pts[:-1]
    if pts.shape[0] < MIN_POINTS:
        raise ContourError(f"{name} has {pts.shape[0]} distinct points; at least {MIN_POINTS} are needed")
    extent = float(np.hypot(*np.ptp(pts, axis=0)))
    if np.abs(pts).max() > MAX_EXTENT or extent > MAX_EXTENT:
        raise ContourError(f"{name} coordinates exceed {MAX_EXTENT:g}: absurd size (wrong units?)")
    if extent < MIN_EXTENT:
        raise ContourError(f"{name} spans only {extent:.3g} units, below {MIN_EXTENT:g}: absurd size")
    centred = pts - pts.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] <= DEGENERACY_RTOL * sv[0]:
        raise ContourError(f"{name} points are collinear: the contour encloses no area")
    area = signed_area(pts)
    if abs(area) <= DEGENERACY_RTOL * extent**2:
        raise ContourError(
            f"{name} encloses zero net area ({area:.3g}): degenerate or a self-intersecting figure-eight"
        )
    pairs = self_crossings(pts)
    if pairs.shape[0]:
        robust = _crosses_robustly(pts, pairs, DEGENERACY_RTOL * extent**2)
        refused = pairs[robust][_loop_share(pts, pairs[robust], area) > LOOP_RTOL]
        if refused.shape[0]:
            i, j = (int(v) for v in refused[0])
            raise ContourError(f"{name} is self-intersecting: edges {i} and {j} cross")
    return pts


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product ``u x v`` row by row, shape (...,)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _loop_share(points: np.ndarray, pairs: np.ndarray, area: float) -> np.ndarray:
    """Area of the smaller loop each crossing edge pair i < j cuts off, as a share of ``|area|``.

    The loops are the polygons from the crossing point X along the contour to X again:
    ``X, p[i+1] .. p[j]`` and ``X, p[j+1] .. p[i]``. Their shoelace sums come from prefix
    sums ``C[k] = sum_{m<k} p_m x p_{m+1}`` of the contour's own terms: the inner loop is
    ``X x p[i+1] + C[j] - C[i+1] + p[j] x X``, the outer one the rest of ``C[n]`` closed
    through X (coordinates centred first, so the sums stay well conditioned).

    Parameters
    ----------
    points : ndarray, shape (N, 2)
    pairs : ndarray of int, shape (P, 2)
        Crossing edges (edge i runs from point i to i+1).
    area : float
        Signed area of the whole contour.

    Returns
    -------
    ndarray, shape (P,)
    """
    p = points - points.mean(axis=0)
    n = p.shape[0]
    nxt = np.roll(p, -1, axis=0)
    c = np.concatenate([[0.0], np.cumsum(_cross(p, nxt))])
    i, j = pairs[:, 0], pairs[:, 1]
    a, b, s_a, d = p[i], nxt[i], p[j], nxt[j]
    r, s = b - a, d - s_a
    t = _cross(s_a - a, s) / _cross(r, s)
    x = a + t[:, None] * r
    inner = _cross(x, b) + c[j] - c[i + 1] + _cross(s_a, x)
    outer = _cross(x, d) + c[n] - c[j + 1] + c[i] + _cross(a, x)
    return 0.5 * np.minimum(np.abs(inner), np.abs(outer)) / abs(area)


def _crosses_robustly(points: np.ndarray, pairs: np.ndarray, tol: float) -> np.ndarray:
    """Which edge pairs cross with every orientation value beyond ``tol`` (not a touch blurred
    by round-off), shape (P,) bool."""
    n = points.shape[0]
    i, j = pairs[:, 0], pairs[:, 1]
    a, b, c, d = points[i], points[(i + 1) % n], points[j], points[(j + 1) % n]
    sides = np.stack([_cross(b - a, c - a), _cross(b - a, d - a), _cross(d - c, a - c), _cross(d - c, b - c)])
    return (sides[0] * sides[1] < 0) & (sides[2] * sides[3] < 0) & (np.abs(sides).min(axis=0) > tol)


def signed_area(points: np.ndarray) -> float:
    """Shoelace signed area of the closed polygon through ``points``, shape (N, 2).

    Positive when the vertices run counter-clockwise in a right-handed (x right, y up)
    frame — equivalently clockwise as *seen* in an image with y pointing down.
    """
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def self_crossings(points: np.ndarray, *, chunk: int = 32) -> np.ndarray:
    """Proper crossings between non-adjacent edges of the closed polyline through ``points``.

    Vectorized orientation test: edges ``(p_i, p_{i+1})`` and ``(p_j, p_{j+1})`` cross when
    each one's endpoints lie strictly on opposite sides of the other's line. Touching or
    overlapping edges (a pixel contour doubling back along a one-pixel-wide protrusion) do
    not count. Up to ``chunk`` points all N² pairs are tested at once; longer polylines
    test only the pairs whose bounding boxes overlap (sweep over x, in batches), which is
    near O(N log N) for a contour instead of O(N²).

    Parameters
    ----------
    points : ndarray, shape (N, 2)
    chunk : int
        Largest N tested densely.

    Returns
    -------
    ndarray, shape (K, 2), int
        Index pairs ``(i, j)``, ``i < j``, sorted, of crossing edges (edge i runs from point i to i+1).
    """
    a = np.asarray(points, dtype=float)
    n = a.shape[0]
    b = np.roll(a, -1, axis=0)
    d = b - a
    if n <= chunk:
        s_a = _side(a, d, a)  # s_a[i, j]: side of edge i's line that point j lies on
        straddle = s_a * np.roll(s_a, -1, axis=1) < 0  # edge j = (p_j, p_{j+1}) straddles line i
        hit = np.triu(straddle & straddle.T, k=2)
        hit[0, n - 1] = False  # the first and last edges share point 0
        return np.argwhere(hit)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(lo[:, 0], kind="stable")
    x_lo = lo[order, 0]
    # sorted edge k overlaps in x the sorted edges k+1 .. last[k]-1 (and only those after it)
    last = np.searchsorted(x_lo, hi[order, 0], side="right")
    counts = np.maximum(last - np.arange(n) - 1, 0)
    cum = np.cumsum(counts)
    # side of point p relative to edge e's line: perp(d_e) · p − perp(d_e) · a_e (1-D columns:
    # gathers of single columns are much cheaper than of (K, 2) rows)
    px, py = -d[:, 1], d[:, 0]
    off = px * a[:, 0] + py * a[:, 1]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    lo_y, hi_y = lo[:, 1], hi[:, 1]
    found = []
    batch, k0 = 1 << 20, 0
    while k0 < n:
        done = int(cum[k0 - 1]) if k0 else 0
        k1 = max(k0 + 1, int(np.searchsorted(cum, done + batch, side="right")))
        ks = np.arange(k0, min(k1, n))
        reps = counts[ks]
        k_rep = np.repeat(ks, reps)
        partner = k_rep + 1 + np.arange(k_rep.shape[0]) - np.repeat(np.cumsum(reps) - reps, reps)
        i, j = np.minimum(order[k_rep], order[partner]), np.maximum(order[k_rep], order[partner])
        keep = (lo_y[i] <= hi_y[j]) & (lo_y[j] <= hi_y[i]) & (j >= i + 2) & ~((i == 0) & (j == n - 1))
        i, j = i[keep], j[keep]
        pxi, pyi, pxj, pyj, off_i, off_j = px[i], py[i], px[j], py[j], off[i], off[j]
        j_straddles_i = (pxi * ax[j] + pyi * ay[j] - off_i) * (pxi * bx[j] + pyi * by[j] - off_i) < 0
        i_straddles_j = (pxj * ax[i] + pyj * ay[i] - off_j) * (pxj * bx[i] + pyj * by[i] - off_j) < 0
        hit = j_straddles_i & i_straddles_j
        found.append(np.column_stack([i[hit], j[hit]]))
        k0 = k1
    pairs = np.concatenate(found).astype(int)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _side(a: np.ndarray, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``cross(d_i, p_j − a_i)`` for every edge i (start a_i, direction d_i) and point p_j, shape (I, J)."""
    perp = np.column_stack([-d[:, 1], d[:, 0]])  # cross(d, v) = perp(d) · v
    return perp @ p.T - np.sum(perp * a, axis=1)[:, None]


def _split_fields(line: str) -> list[str]:
    """Fields of one CSV line: comma-, semicolon- or whitespace-separated; trailing empties dropped."""
    for sep in (",", ";"):
        if sep in line:
            fields = [f.strip() for f in line.split(sep)]
            while fields and not fields[-1]:
                fields.pop()
            return fields
    return line.split()


#: Image suffixes read as masks by :func:`load_contour`; anything else is read as CSV.
MASK_SUFFIXES = (".png", ".bmp", ".tif", ".tiff", ".jpg", ".jpeg")


def contour_from_mask(mask: np.ndarray) -> np.ndarray:
    """Largest outer contour of a binary mask, every boundary pixel (CHAIN_APPROX_NONE).

    Parameters
    ----------
    mask : ndarray, shape (H, W)
        Nonzero pixels are the object.

    Returns
    -------
    ndarray, shape (N, 2), float
        Pixel coordinates ``(x = column, y = row)``, image y down.
    """
    import cv2

    m = np.asarray(mask)
    if m.ndim != 2:
        raise ContourError(f"mask must be 2-D (H, W), got shape {m.shape}")
    if m.size > LIMITS.max_pixels:
        raise ContourError(f"mask has {m.size} pixels, more than the {LIMITS.max_pixels} accepted")
    if m.size and np.all(m != 0):
        raise ContourError("mask fills the whole image: the object's outline is not in view")
    contours, _ = cv2.findContours((m != 0).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise ContourError("mask has no foreground pixels")
    largest = max(contours, key=cv2.contourArea)
    return largest[:, 0, :].astype(float)


def load_contour(path: str | os.PathLike[str]) -> tuple[np.ndarray, bool]:
    """Read a contour from a CSV file (``x, y`` per row, optional header) or a mask image.

    A mask's object is its pixels brighter than half the image's maximum.
    A header line naming columns ``x`` and ``y`` selects them from wider rows (e.g. a
    pandas ``to_csv`` with its index column); without one, rows must have exactly 2 columns.

    Returns
    -------
    points : ndarray, shape (N, 2)
    image_coords : bool
        True for a mask (pixel coordinates, y down).

    Raises
    ------
    ContourFileError
        Missing or unreadable file, non-numeric or wrong-width rows, or an empty mask.
    """
    from kinesym.quiet import quiet_fd
    from kinesym.safe_open import MAX_IMAGE_BYTES, MAX_TABLE_BYTES, check_regular, read_text

    p = Path(path)
    is_mask = p.suffix.lower() in MASK_SUFFIXES
    check_regular(p, limit=MAX_IMAGE_BYTES if is_mask else MAX_TABLE_BYTES, what="contour file",
                  error=ContourFileError)
    if is_mask:
        import cv2

        check_image_file(p, ContourFileError)
        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)  # we report it ourselves
        try:
            with quiet_fd("stderr"):  # decoders that print their own complaints: we report it in one line
                image = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        except cv2.error as exc:  # e.g. more pixels than OpenCV's CV_IO_MAX_IMAGE_PIXELS
            raise ContourFileError(f"{p}: cannot decode the mask ({str(exc).strip()[-120:]})") from None
        finally:
            cv2.utils.logging.setLogLevel(level)
        if image is None:
            raise ContourFileError(f"{p}: not a readable image")
        # object = brighter than half the maximum: 0/1 and 0/255 masks alike, and JPEG ringing
        # around the edge stays background
        try:
            return contour_from_mask(image > image.max() / 2), True
        except ContourError as exc:
            raise ContourFileError(f"{p}: {exc}") from None
    rows = []
    columns = (0, 1)  # of x and y; a header naming "x" and "y" among more columns picks them
    width = 2
    for number, line in enumerate(read_text(p, limit=MAX_TABLE_BYTES, what="contour CSV", error=ContourFileError,
                                                   encoding="utf-8-sig", errors="replace").splitlines(), start=1):
        fields = _split_fields(line)
        if not fields or line.lstrip().startswith("#"):
            continue
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not rows:  # a header line
                names = [f.strip().strip("\"'").lower() for f in fields]
                if "x" in names and "y" in names:
                    columns, width = (names.index("x"), names.index("y")), len(names)
                continue
            raise ContourFileError(f"{p}:{number}: non-numeric value in {line.strip()!r}") from None
        if len(values) != width:
            raise ContourFileError(f"{p}:{number}: expected {width} columns (x, y), got {len(values)}")
        rows.append([values[columns[0]], values[columns[1]]])
    if not rows:
        raise ContourFileError(f"{p}: no (x, y) rows")
    return np.asarray(rows, dtype=float), False
