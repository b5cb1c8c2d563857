"""Normalized Gaussian radial basis functions over the movement phase z in [0, 1].

A ProMP represents each degree of freedom as ``y_d(z) = phi(z)^T w_d`` (Paraschos et al. 2013,
eq. 1; the paper's eq. 5 stacks this over the 16 dims). All DOFs share one basis, so the
design matrix of a demonstration is the small (T, K) matrix ``Phi`` and never the
block-diagonal (D*T, D*K) one.

The basis is *normalized* (each row sums to 1, a partition of unity):

    b_k(z)   = exp(-(z - c_k)^2 / (2 sigma^2)),   c_k = k / (K - 1),   sigma = width / (K - 1)
    phi_k(z) = b_k(z) / sum_j b_j(z)

so a constant trajectory ``y = a`` is represented exactly by ``w = a * 1`` — the property
that lets :class:`~kinesym.promp.model.ProMP` standardize DOFs internally without hidden
offsets. With ``K = 1`` the basis is the constant 1.
"""

from __future__ import annotations

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.validate.limits import LIMITS


class RBFBasis:
    """K normalized Gaussian RBFs with centres spread evenly over phase [0, 1].

    Parameters
    ----------
    n_basis : int
        Number of basis functions K (>= 1).
    width : float
        Standard deviation of each Gaussian in units of the centre spacing ``1 / (K - 1)``
        (> 0). 1.0 gives neighbouring functions crossing at ~0.6 of their peak.
    """

    def __init__(self, n_basis: int, width: float = 1.0) -> None:
        if isinstance(n_basis, bool) or not isinstance(n_basis, int | np.integer) or n_basis < 1:
            raise InvalidParameterError(f"n_basis must be an integer >= 1, got {n_basis!r}")
        if n_basis > LIMITS.max_basis:
            raise InvalidParameterError(f"n_basis must be <= {LIMITS.max_basis}, got {n_basis}")
        try:
            width = float(width)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"width must be a positive finite number, got {width!r}") from None
        if not np.isfinite(width) or width <= 0:
            raise InvalidParameterError(f"width must be a positive finite number, got {width!r}")
        self.n_basis = int(n_basis)
        self.width = width
        spacing = 1.0 / (self.n_basis - 1) if self.n_basis > 1 else 1.0
        self.centers = np.linspace(0.0, 1.0, self.n_basis)
        self.sigma = width * spacing

    def _unnormalized_log(self, z: np.ndarray) -> np.ndarray:
        # log b_k(z) shifted by its row maximum; the shift cancels in the normalization and
        # keeps far extrapolation (z well outside [0, 1]) free of 0/0.
        diff = (z[:, None] - self.centers[None, :]) * (1.0 / self.sigma)
        logb = diff * diff
        logb *= -0.5
        logb -= logb.max(axis=1, keepdims=True)
        return logb

    def __call__(self, phases: np.ndarray | float) -> np.ndarray:
        """Basis activations ``Phi[t, k] = phi_k(z_t)``.

        Parameters
        ----------
        phases : float or array-like, shape (n,)
            Phases z (finite; usually in [0, 1]).

        Returns
        -------
        ndarray, shape (n, K)
            Rows sum to 1.
        """
        z = as_phases(phases)
        if self.n_basis == 1:
            return np.ones((z.shape[0], 1))
        b = np.exp(self._unnormalized_log(z))
        b /= b.sum(axis=1, keepdims=True)
        return b

    def derivative(self, phases: np.ndarray | float) -> np.ndarray:
        """Derivative ``d phi_k / d z`` of the normalized basis, shape (n, K), per unit phase.

        Quotient rule on ``phi_k = b_k / S``: ``phi_k' = phi_k * (g_k - sum_j phi_j g_j)`` with
        ``g_k = b_k' / b_k = -(z - c_k) / sigma^2``. Divide by the duration (s) for per-second
        velocities.
        """
        z = as_phases(phases)
        if self.n_basis == 1:
            return np.zeros((z.shape[0], 1))
        phi = self(z)
        g = -(z[:, None] - self.centers[None, :]) / self.sigma**2
        return phi * (g - np.sum(phi * g, axis=1, keepdims=True))

    def mean_activation(self, n_grid: int = 201) -> np.ndarray:
        """Phase average ``integral_0^1 phi(z) dz``, shape (K,), by the trapezoid rule.

        Sums to 1, so ``mean_activation() @ w_d`` is the time-average of DOF d.
        """
        phi = self(np.linspace(0.0, 1.0, n_grid))
        avg = 0.5 * (phi[:-1] + phi[1:]).mean(axis=0)  # trapezoid rule on a uniform grid
        return avg / avg.sum()

    def to_dict(self) -> dict[str, float | int | str]:
        """JSON-ready description (kind, n_basis, width)."""
        return {"kind": "rbf", "n_basis": self.n_basis, "width": self.width}


def as_phases(phases: np.ndarray | float, *, name: str = "phases") -> np.ndarray:
    """Validate phases as a finite 1-D float array, shape (n,); a scalar becomes shape (1,)."""
    try:
        z = np.asarray(phases, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be numeric, got {type(phases).__name__}") from None
    if z.ndim == 0:
        z = z.reshape(1)
    if z.ndim != 1:
        raise InvalidParameterError(f"{name} must be a scalar or 1-D array, got shape {z.shape}")
    if z.shape[0] == 0:
        raise InvalidParameterError(f"{name} is empty")
    if not np.all(np.isfinite(z)):
        raise InvalidParameterError(f"{name} contains NaN or inf")
    return z
