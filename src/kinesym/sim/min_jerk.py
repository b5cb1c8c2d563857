"""The minimum-jerk time scaling every simulated motion is timed by (Flash & Hogan 1985).

The teacher's reaches, the grasp's lift, the skills' scripts, the simulated partner's hand
and the handover's goal blend all ease in and out with this one profile.
"""

from __future__ import annotations

import numpy as np


def min_jerk(tau: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk time scaling ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` (Flash & Hogan 1985: the jerk-optimal
    point-to-point profile with zero velocity and acceleration at both ends).

    Parameters
    ----------
    tau : float or ndarray, any shape
        Normalised time; clipped to [0, 1].

    Returns
    -------
    ndarray, the shape of ``tau``
        The fraction of the way covered, from 0 at τ = 0 to 1 at τ = 1 (0-d for a scalar).
    """
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5
