"""Results of ``kinesym demo`` trials: what a task perceived and staged, and how each reach mode did.

:class:`TrialResult` is one trial (``to_dict`` gives its ``trials[]`` row of report.json);
:class:`ModeResult` one executed reach mode; :class:`Percept` and :class:`Scene` are what a
task (:mod:`kinesym.pipeline.tasks`) perceived and staged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinesym.types import ObjectObservation, RGBDFrame

#: Report key of each reach mode's sub-result in ``trials[]`` (kept from the first report format).
MODE_KEYS = {"promp": "pure_promp", "promp+ik": "corrected"}


@dataclass(frozen=True, eq=False)
class Percept:
    """What a task perceived in one chest-camera frame.

    Attributes
    ----------
    state9 : ndarray, shape (9,)
        The paper's object state ``[centroid, grasp point 1, grasp point 2]`` (camera frame, m).
    observation : ObjectObservation
        The full observation (camera frame).
    target : ndarray, shape (3,)
        Where the grasp point (between the fingertips) must end (world, m).
    yaw : float
        Gripper yaw at the target for :func:`~kinesym.sim.robot.top_down_quaternion` (rad).
    midpoint : ndarray, shape (3,) or None
        Raw midpoint of the perceived grasp points (world, m); None for a hand.
    frame : RGBDFrame
    """

    state9: np.ndarray
    observation: ObjectObservation
    target: np.ndarray
    yaw: float
    midpoint: np.ndarray | None
    frame: RGBDFrame


@dataclass(frozen=True)
class Scene:
    """A staged trial: the true pose of what is reached for, and its body (None for a marker)."""

    position: tuple[float, float, float]
    orientation: str
    yaw: float
    body: int | None = None


@dataclass
class ModeResult:
    """Outcome of one executed reach (one reach mode).

    Attributes
    ----------
    success : bool
        The task's judge (physics for objects, distance for a hand).
    reason : str
        Why not, "" on success.
    grasp_error_m : float
        Final grasp point to the perceived target (m).
    midpoint_error_m, lift_m, true_hand_error_m : float or None
        Task-specific extras (None = not measured; left out of :meth:`to_dict`).
    """

    success: bool
    reason: str
    grasp_error_m: float
    midpoint_error_m: float | None = None
    lift_m: float | None = None
    true_hand_error_m: float | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {"success": self.success, "reason": self.reason, "grasp_error_m": self.grasp_error_m}
        for name in ("midpoint_error_m", "lift_m", "true_hand_error_m"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out


@dataclass
class TrialResult:
    """One novel placement: what was staged, perceived, executed and judged.

    ``success``, ``grasp_error_m`` and ``midpoint_error_m`` are those of ``reach_mode``, the
    mode that ran; ``modes`` holds every executed mode by report key (``"pure_promp"``, and
    ``"corrected"`` when the IK correction ran).
    """

    position: list[float]
    orientation: str
    yaw: float
    region: str
    reach_mode: str
    modes: dict[str, ModeResult] = field(default_factory=dict)
    reason: str = ""  #: why nothing was executed (perception, reachability), "" otherwise
    target: list[float] | None = None
    perceived_midpoint: list[float] | None = None
    limit_violation_rad: float | None = None
    promp_end_error_m: float | None = None
    perception: dict[str, Any] | None = None  #: errors against the true scene (boxes: orientation)

    @property
    def executed(self) -> ModeResult | None:
        """The result of the mode that ran, None when nothing was executed."""
        return self.modes.get(MODE_KEYS[self.reach_mode])

    @property
    def success(self) -> bool:
        return bool(self.executed and self.executed.success)

    @property
    def grasp_error_m(self) -> float | None:
        return self.executed.grasp_error_m if self.executed else None

    @property
    def failure_reason(self) -> str | None:
        why = self.reason or (self.executed.reason if self.executed else "")
        return why or None

    def to_dict(self) -> dict[str, Any]:
        """The ``trials[]`` row of report.json."""
        out: dict[str, Any] = {
            "position": list(self.position), "orientation": self.orientation, "yaw": self.yaw, "region": self.region,
            "reach_mode": self.reach_mode, "success": self.success, "grasp_error_m": self.grasp_error_m,
            "reason": self.failure_reason or "", "failure_reason": self.failure_reason,
        }
        if self.executed is not None and self.executed.midpoint_error_m is not None:
            out["midpoint_error_m"] = self.executed.midpoint_error_m
        for name in ("limit_violation_rad", "promp_end_error_m", "target", "perceived_midpoint", "perception"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        out.update({key: mode.to_dict() for key, mode in self.modes.items()})
        return out
