"""Repeated conditioning as a matrix-vector product: the value-independent part, cached.

Observing the same DOFs at the same phases with the same noise (a skill conditioned on each
new object, a handover conditioned frame after frame) changes only the observed values. The
gain ``P = L^-1 H Sigma``, the Cholesky factor L of ``S = H Sigma H^T + R``, the posterior
covariance ``Sigma - P^T P`` (:func:`kinesym.promp.condition.factor_update`) and, for many
phases, the compression map of :func:`kinesym.promp.condition.compression` depend on the
dims, phases and noise only. :class:`UpdateCache` keeps them per (mode, dims, phases, noise)
for one weight covariance; a hit costs the innovation, one small triangular solve and one
matrix-vector product (:meth:`Update.apply`), exactly the arithmetic of the uncached update.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kinesym.promp import condition as _cond

_trtrs = _cond.lapack.dtrtrs

#: Distinct (dims, phases, noise) kept per model; the least recently used is dropped past it.
MAX_ENTRIES = 32


@dataclass(frozen=True, eq=False)
class Update:
    """The value-independent part of one conditioning (see the module docstring).

    Attributes
    ----------
    dims : ndarray of int, shape (q,)
    a_dof : ndarray, shape (r, K)
        Per-DOF observation matrix (basis rows, the compressed form, or the mean activation).
    compress : ndarray, shape (r, n) or None
        Maps observed values (n, q) to the compressed ones (r, q); None if not compressed.
    chol : ndarray, shape (m, m)
    gain_t : ndarray, shape (m, D*K)
    cov_post : ndarray, shape (D*K, D*K)
        Read-only: every posterior from this entry shares it.
    log_det : float
    mean : ndarray, shape (D*K,)
        The prior mean this entry was built for.
    white_prior : ndarray, shape (m,)
        ``L^-1 H mu``, so that the whitened innovation is ``L^-1 y - L^-1 H mu``.
    """

    dims: np.ndarray
    a_dof: np.ndarray
    compress: np.ndarray | None
    chol: np.ndarray
    gain_t: np.ndarray
    cov_post: np.ndarray
    log_det: float
    mean: np.ndarray
    white_prior: np.ndarray

    def apply(self, values: np.ndarray) -> tuple[np.ndarray, float]:
        """Posterior mean (D*K,) and log evidence for observed ``values`` (n, q).

        ``mu' = mu + P^T (L^-1 y - L^-1 H mu)``: one triangular solve of size m and one
        (m, D*K) matrix-vector product.
        """
        y_dof = values if self.compress is None else self.compress @ values
        y = y_dof[0] if y_dof.shape[0] == 1 else y_dof.T.reshape(-1)  # dim-major
        white = _trtrs(self.chol, y, lower=1)[0] - self.white_prior
        return self.mean + white @ self.gain_t, _cond.log_evidence(white, self.log_det)


def build_update(mean: np.ndarray, cov: np.ndarray, dims: np.ndarray, phi: np.ndarray, noise_dof: np.ndarray,
                 *, compress: bool) -> Update:
    """Factor the update of ``w ~ N(mean, cov)`` observed through ``phi`` (n, K) on ``dims``.

    ``compress`` replaces ``phi`` by its information-form compression (for n > K phases).
    """
    if compress:
        a_dof, c = _cond.compression(phi)
    else:
        a_dof, c = phi, None
    noise = np.repeat(noise_dof, a_dof.shape[0])
    chol, gain_t, cov_post, log_det = _cond.factor_update(cov, dims, a_dof, noise)
    cov_post.setflags(write=False)
    h_mean = np.matmul(mean.reshape(-1, a_dof.shape[1])[dims], a_dof.T).reshape(-1)
    white_prior = _trtrs(chol, h_mean, lower=1)[0]
    return Update(dims, a_dof, c, chol, gain_t, cov_post, log_det, mean, white_prior)


class UpdateCache:
    """Least-recently-used :class:`Update` entries of one weight covariance.

    The cache checks the identity of the mean and covariance it serves: a model whose
    ``weight_mean`` or ``weight_cov`` is replaced (a new fit, a load) starts afresh. The
    weight arrays are treated as immutable.
    """

    def __init__(self) -> None:
        self._prior: tuple[np.ndarray, np.ndarray] | None = None
        self._entries: OrderedDict[tuple, Update] = OrderedDict()

    def get(self, mean: np.ndarray, cov: np.ndarray, key: tuple, build: Callable[[], Update]) -> Update:
        """The entry for ``key``, built by ``build()`` on a miss."""
        prior = self._prior
        if prior is None or prior[0] is not mean or prior[1] is not cov:
            self._prior = (mean, cov)
            self._entries.clear()
        entry = self._entries.get(key)
        if entry is None:
            entry = build()
            self._entries[key] = entry
            if len(self._entries) > MAX_ENTRIES:
                self._entries.popitem(last=False)
        else:
            self._entries.move_to_end(key)
        return entry

    def __len__(self) -> int:
        return len(self._entries)
