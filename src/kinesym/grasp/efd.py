"""Elliptical Fourier Descriptor model of a closed contour, with analytic differential geometry.

The model is the paper's eq. 1–2 (Kuhl & Giardina 1982) with the parameter scaled to
``t ∈ [0, 1)`` (``t = s / T``, s the polygon's arc length, T its perimeter):

    x(t) = A0 + Σ_{n=1..k} a_n cos 2πnt + b_n sin 2πnt
    y(t) = C0 + Σ_{n=1..k} c_n cos 2πnt + d_n sin 2πnt

Coefficients come from :mod:`pyefd`, unnormalized (grasp points need the real pose), in
its ``[a_n, b_n, c_n, d_n]`` row convention; ``t = 0`` is the contour's first point.
pyefd has no derivatives, so they are written out here:

    r′(t)  = Σ 2πn (−(a_n, c_n) sin 2πnt + (b_n, d_n) cos 2πnt)
    r″(t)  = −Σ (2πn)² ((a_n, c_n) cos 2πnt + (b_n, d_n) sin 2πnt)

* unit tangent ``T = r′ / |r′|`` (the paper's "first derivatives compute the tangent");
* outward unit normal ``n = s · (T_y, −T_x)`` with ``s`` the sign of the enclosed area
  ``π Σ n (a_n d_n − b_n c_n)``; this is algebraic, so it is outward in whatever frame the
  contour was given (pixels with y down included);
* signed curvature ``κ = s · (x′y″ − y′x″) / |r′|³`` — positive where the shape is convex
  whatever the contour's orientation. (The paper's eq. 3 keeps only the *sign* of
  curvature; |r″| would be wrong because t is not the model's own arc length.)
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np
import pyefd

from kinesym.errors import ContourError, InvalidParameterError
from kinesym.grasp.contour import as_contour

#: Default number of harmonics. Order 10 flattens curvature extremes (an 80×40 ellipse
#: loses ~5 % of its peak curvature); much higher orders fit pixel noise as false concavities.
DEFAULT_ORDER = 20
MAX_ORDER = 1000


@dataclass(frozen=True, eq=False)
class EFD:
    """A fitted EFD model (paper eq. 1–2); evaluate it at parameters ``t ∈ [0, 1)``.

    Attributes
    ----------
    coeffs : ndarray, shape (order, 4)
        Rows ``[a_n, b_n, c_n, d_n]`` for n = 1..order, as ``pyefd`` returns them.
    locus : ndarray, shape (2,)
        ``(A0, C0)``: the DC term, i.e. the model's mean point, contour units.
    orientation : int
        +1 if the model's signed area is positive in the contour's frame, −1 otherwise.
    """

    coeffs: np.ndarray
    locus: np.ndarray
    orientation: int

    @property
    def order(self) -> int:
        """Number of harmonics k."""
        return int(self.coeffs.shape[0])

    @property
    def area(self) -> float:
        """Unsigned area enclosed by the model, contour units² (|π Σ n (a_n d_n − b_n c_n)|)."""
        return abs(_signed_area(self.coeffs))

    def derivatives(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points, first and second derivatives with respect to t.

        Parameters
        ----------
        t : float or array_like, shape (M,)
            Contour parameters; periodic with period 1.

        Returns
        -------
        r, r1, r2 : ndarray, shape (M, 2)
            ``r(t)``, ``r′(t)`` and ``r″(t)`` (contour units, per unit t, per unit t²).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = 2.0 * np.pi * np.arange(1, self.order + 1)
        phase = np.multiply.outer(t, w)  # (M, k)
        cos, sin = np.cos(phase), np.sin(phase)
        ac = self.coeffs[:, [0, 2]]  # (k, 2): cosine coefficients of x and y
        bd = self.coeffs[:, [1, 3]]  # (k, 2): sine coefficients
        r = self.locus + cos @ ac + sin @ bd
        r1 = (cos * w) @ bd - (sin * w) @ ac
        w2 = w * w
        r2 = -((cos * w2) @ ac + (sin * w2) @ bd)
        return r, r1, r2

    def points(self, t: np.ndarray | float) -> np.ndarray:
        """Model points r(t), shape (M, 2), contour units."""
        return self.derivatives(t)[0]

    def tangents(self, t: np.ndarray | float) -> np.ndarray:
        """Unit tangents r′/|r′| in the direction of increasing t, shape (M, 2) (NaN at a cusp)."""
        return _unit(self.derivatives(t)[1])

    def normals(self, t: np.ndarray | float) -> np.ndarray:
        """Outward unit normals, shape (M, 2), in the contour's own frame."""
        return _outward(self.tangents(t), self.orientation)

    def curvature(self, t: np.ndarray | float) -> np.ndarray:
        """Signed curvature κ = s (x′y″ − y′x″)/|r′|³, shape (M,), 1/contour units; > 0 where convex."""
        _, r1, r2 = self.derivatives(t)
        return _curvature(r1, r2, self.orientation)

    def frame(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Points, unit tangents, outward normals and curvature from one evaluation.

        Returns
        -------
        points, tangents, normals : ndarray, shape (M, 2)
        curvature : ndarray, shape (M,)
        """
        r, r1, r2 = self.derivatives(t)
        tangents = _unit(r1)
        return r, tangents, _outward(tangents, self.orientation), _curvature(r1, r2, self.orientation)


def fit_efd(contour: object, order: int = DEFAULT_ORDER) -> EFD:
    """Fit the paper's eq. 1–2 EFD model to a closed contour with ``pyefd``.

    Parameters
    ----------
    contour : array_like, shape (N, 2) or (N, 1, 2)
        Contour vertices (OpenCV layout accepted), closed or open, either orientation,
        duplicates allowed; see :func:`kinesym.grasp.contour.as_contour`.
    order : int
        Number of harmonics k, 1..1000 (default 20).

    Returns
    -------
    EFD
        ``coeffs`` equal ``pyefd.elliptic_fourier_descriptors(contour, order)`` and
        ``locus`` equals ``pyefd.calculate_dc_coefficients(contour)``.

    Raises
    ------
    ContourError
        Degenerate contour (see :func:`~kinesym.grasp.contour.as_contour`).
    InvalidParameterError
        ``order`` not an integer in 1..1000.
    """
    return fit_validated(as_contour(contour), order)


def fit_validated(pts: np.ndarray, order: int) -> EFD:
    """:func:`fit_efd` for points already checked by :func:`~kinesym.grasp.contour.as_contour`."""
    try:
        k = operator.index(order)
    except TypeError:
        raise InvalidParameterError(f"order must be an integer, got {order!r}") from None
    if not 1 <= k <= MAX_ORDER:
        raise InvalidParameterError(f"order must be in 1..{MAX_ORDER}, got {k}")
    coeffs = pyefd.elliptic_fourier_descriptors(pts, order=k, normalize=False)
    locus = np.asarray(pyefd.calculate_dc_coefficients(pts), dtype=float)
    area = _signed_area(coeffs)
    if not np.isfinite(coeffs).all() or abs(area) <= 1e-9 * float(np.ptp(pts, axis=0).max()) ** 2:
        raise ContourError(f"the order-{k} EFD model of the contour encloses no area")
    return EFD(coeffs=coeffs, locus=locus, orientation=1 if area > 0 else -1)


def _signed_area(coeffs: np.ndarray) -> float:
    """Signed area of an EFD model: ½∮(x dy − y dx) = π Σ n (a_n d_n − b_n c_n)."""
    n = np.arange(1, coeffs.shape[0] + 1)
    return float(np.pi * np.sum(n * (coeffs[:, 0] * coeffs[:, 3] - coeffs[:, 1] * coeffs[:, 2])))


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, v / norm, np.nan)


def _outward(tangents: np.ndarray, orientation: int) -> np.ndarray:
    # Rotating the tangent by −90° points right of the direction of travel, which is the
    # outside of a positively oriented curve; flip for a negatively oriented one.
    return orientation * np.column_stack([tangents[:, 1], -tangents[:, 0]])


def _curvature(r1: np.ndarray, r2: np.ndarray, orientation: int) -> np.ndarray:
    cross = r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]
    speed = np.hypot(r1[:, 0], r1[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(speed > 0, orientation * cross / speed**3, np.nan)
