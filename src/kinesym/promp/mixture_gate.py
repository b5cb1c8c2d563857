"""The context gate of a family mixture: which posture family, given the object.

Posture families switch sharply across the workspace (the swivel flips over a few mm of the
object's y). The Gaussian evidence of the context under each component,
``pi_k N(y_c | H_c mu_k, H_c Sigma_k H_c^T + R)``, is a smooth (quadratic) function of the
context whose slope is bounded by the families' own spread — it cannot flip sharply, and with
near-collinear context dims (a grasp point is the centroid plus a small offset) it weighs
noise directions. The gate is instead the discriminative softmax of a mixture of experts
(Jordan & Jacobs, Neural Computation 6, 1994, eq. 5; Bishop 2006, eq. 4.104):

    p(k | x) = exp(a_k^T z + b_k) / sum_j exp(a_j^T z + b_j),   z = (x - center) / spread

fitted to the partition's responsibilities ``r_ik`` by minimizing the L2-penalized cross
entropy ``- sum_ik r_ik log p(k | x_i) + lambda / 2 sum_k |a_k|^2`` (Bishop 2006, eq. 4.108;
L-BFGS, analytic gradient ``sum_i (p_ik - r_ik) z_i + lambda a_k``). ``x`` is the context at
phase 0 (the object state) and ``center`` its training mean.

**One spread for all context dims**, in the model's units (the rms deviation over all of
them), not one per dim: a noise-only dim such as a fixed object height would, standardized on
its own, weigh as much as the object's position across the table, and with ~36 demos in 9
dims a separating softmax finds in-sample use for it. Measured on the two-family reaches
(:mod:`kinesym.promp.synthetic_families`, 12 leave-one-out folds, seeds 0/1/2): per-dim
standardization gave 0.53/0.95/0.54 of the single ProMP's joint RMSE (on seed 1 the height
got a coefficient as large as y's), one spread 0.54/0.58/0.51. ``lambda`` = 0.1 (1
gave 0.66/0.66/0.61 and softer gates).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize

from kinesym.promp.mixture_em import log_sum_exp

GATE_PENALTY = 0.1  #: lambda of the penalized cross entropy (module docstring)


@dataclass(frozen=True)
class ContextGate:
    """Softmax gate over the context dims (module docstring).

    Attributes
    ----------
    dims : ndarray of int, shape (c,)
        The context dims the gate reads.
    center, spread : ndarray, shape (c,)
        Standardization of the context values (model units; ``spread`` is one number in the
        model's units, module docstring).
    coef : ndarray, shape (M, c)
    intercept : ndarray, shape (M,)
    """

    dims: np.ndarray
    center: np.ndarray
    spread: np.ndarray
    coef: np.ndarray
    intercept: np.ndarray

    def log_probs(self, x: np.ndarray) -> np.ndarray:
        """``log p(k | x)`` for context values x (n, c) or (c,), shape (n, M) or (M,)."""
        z = (np.asarray(x, dtype=float) - self.center) / self.spread
        a = z @ self.coef.T + self.intercept
        return a - log_sum_exp(a, axis=-1)[..., None]

    def rescaled(self, offset: np.ndarray, scale: np.ndarray) -> ContextGate:
        """The same gate for values ``x = scale x~ + offset`` of its dims (standardized -> original units)."""
        return ContextGate(self.dims, offset + scale * self.center, scale * self.spread, self.coef, self.intercept)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (lists)."""
        return {"dims": self.dims.tolist(), "center": self.center.tolist(), "spread": self.spread.tolist(),
                "coef": self.coef.tolist(), "intercept": self.intercept.tolist()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ContextGate:
        """Inverse of :meth:`to_dict` (shapes are the caller's to check)."""
        return cls(np.asarray(d["dims"], dtype=int), *(np.asarray(d[k], dtype=float)
                                                       for k in ("center", "spread", "coef", "intercept")))


def fit_gate(dims: np.ndarray, x: np.ndarray, resp: np.ndarray, units: np.ndarray,
             penalty: float = GATE_PENALTY) -> ContextGate:
    """Softmax gate of context values x (N, c) on responsibilities ``resp`` (N, M) (module docstring).

    ``units`` (c,) converts x to the model's units (``x * units``: the ProMP's per-dim scale
    for standardized values); the gate's spread is one number in those units.
    """
    n, c = x.shape
    m = resp.shape[1]
    center = x.mean(axis=0)
    common = float(np.sqrt(np.mean(((x - center) * units) ** 2)))
    spread = (common if common > 0 else 1.0) / units
    z = (x - center) / spread

    def loss(theta: np.ndarray) -> tuple[float, np.ndarray]:
        coef, intercept = theta[:m * c].reshape(m, c), theta[m * c:]
        a = z @ coef.T + intercept
        log_p = a - log_sum_exp(a, axis=1)[:, None]
        diff = np.exp(log_p) - resp  # (N, M)
        value = -float(np.sum(resp * log_p)) + 0.5 * penalty * float(np.sum(coef * coef))
        grad = np.concatenate([(diff.T @ z + penalty * coef).ravel(), diff.sum(axis=0)])
        return value, grad

    start = np.concatenate([np.zeros(m * c), np.log(np.maximum(resp.mean(axis=0), 1e-12))])
    theta = minimize(loss, start, jac=True, method="L-BFGS-B", options={"maxiter": 500}).x
    return ContextGate(np.asarray(dims, dtype=int), center, spread, theta[:m * c].reshape(m, c), theta[m * c:])
