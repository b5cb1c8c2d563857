"""Where a movement of the partner's hand starts and ends in a stream of glove positions.

Phase estimation (Maeda et al., IJRR 2017, §3) needs the movement's start: phase 0. A person
pauses before moving, for a time nobody knows, so the start is detected: the movement starts
at the last frame at which the glove was still within :data:`ONSET_M` of where it rested, the
frame before the first one that left that ball. It ends once the glove has stayed within
:data:`STILL_M` for :data:`STILL_S`. The recogniser's models are learned from watched motions
cut by this same detector, so phase 0 of a model means "the detector fired", whatever the pause.

At 15 Hz and 2 cm, a 30 cm reach at nominal speed fires at about 15 % of the true movement
(minimum jerk moves 2 cm by then): what comes before is, for any recogniser, a hand at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The glove must leave a ball of this radius around its rest position to start a movement (m).
ONSET_M = 0.01
#: A movement ends when the glove stays within this distance (m) ...
STILL_M = 0.01
#: ... for this long (s).
STILL_S = 0.3


@dataclass
class OnsetDetector:
    """Incremental start/end detector over glove positions (module docstring).

    Attributes
    ----------
    moving : bool
        Whether a movement is in progress.
    t0_s : float
        Start time of the current (or last) movement (s, the stream's clock); NaN before any.
    onset_m, still_m, still_s : float
        Thresholds (m, m, s).
    """

    onset_m: float = ONSET_M
    still_m: float = STILL_M
    still_s: float = STILL_S
    moving: bool = False
    t0_s: float = float("nan")

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the stream: no rest position, no movement."""
        self.moving, self.t0_s = False, float("nan")
        self._rest: np.ndarray | None = None
        self._prev: tuple[float, np.ndarray | None] | None = None
        self._still_since: tuple[float, np.ndarray] | None = None

    def push(self, t: float, xyz: np.ndarray | None) -> str | None:
        """Feed one frame (``xyz`` None = glove not seen); returns ``"start"``, ``"end"`` or None.

        On ``"start"`` the movement began at the previous frame (:attr:`t0_s`); that frame and
        this one belong to it. On ``"end"`` this frame is the movement's last.
        """
        event = None
        if xyz is None:
            self._prev = (t, None) if not self.moving else self._prev
            return None
        if not self.moving:
            if self._rest is None:
                self._rest = xyz
            elif float(np.linalg.norm(xyz - self._rest)) > self.onset_m:
                self.moving = True
                self.t0_s = self._prev[0] if self._prev is not None else t
                self._still_since = (t, xyz)
                event = "start"
            self._prev = (t, xyz)
            return event
        anchor_t, anchor = self._still_since  # type: ignore[misc]
        if float(np.linalg.norm(xyz - anchor)) > self.still_m:
            self._still_since = (t, xyz)
        elif t - anchor_t >= self.still_s:
            self.moving, self._rest, self._prev = False, xyz, (t, xyz)
            event = "end"
        return event


def first_movement(t: np.ndarray, glove: np.ndarray, detector: OnsetDetector | None = None) -> int | None:
    """Index of the frame at which the first movement starts in a recording (None: the hand never moved).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Frame times (s).
    glove : ndarray, shape (n, 3)
        Glove positions (m); NaN rows are missed frames.
    detector : OnsetDetector, optional
        Thresholds (default :data:`ONSET_M` …); it is reset first.
    """
    det = detector or OnsetDetector()
    det.reset()
    for ti, xi in zip(t, glove, strict=True):
        if det.push(float(ti), None if np.any(np.isnan(xi)) else xi) == "start":
            return int(np.searchsorted(t, det.t0_s))
    return None


__all__ = ["ONSET_M", "STILL_M", "STILL_S", "OnsetDetector", "first_movement"]
