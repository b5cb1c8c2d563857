"""Small frozen dataclasses that cross stage boundaries.

Stages never import each other sideways; what one stage hands the next is one of these.
Arrays are numpy; 3D quantities are in metres; angles in radians; times in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from kinesym.errors import DemonstrationError, FrameError, TransformError
from kinesym.validate.limits import LIMITS
from kinesym.validate.params import as_real_array, check_rigid_transform

# --- perception ------------------------------------------------------------------------


def _float_array(value: Any, name: str) -> np.ndarray:
    if np.iscomplexobj(value):
        raise FrameError(f"{name} holds complex numbers; it must be real")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise FrameError(f"{name} must be a numeric matrix, got {type(value).__name__}") from None


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One registered colour + depth image from a pinhole RGB-D sensor.

    Attributes
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
    depth : ndarray, shape (H, W), float32
        Metres along the optical axis; 0 or NaN marks a hole (no return).
    K : ndarray, shape (3, 3)
        Intrinsics ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` in pixels.
    T_world_camera : ndarray, shape (4, 4)
        Pose of the camera's optical frame (x right, y down, z forward) in the world.
    """

    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    T_world_camera: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        rgb, depth = np.asarray(self.rgb), np.asarray(self.depth)
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise FrameError(f"rgb must have shape (H, W, 3), got {rgb.shape}")
        if rgb.dtype != np.uint8:
            raise FrameError(f"rgb must be uint8, got {rgb.dtype}")
        if depth.ndim != 2 or depth.shape != rgb.shape[:2]:
            raise FrameError(f"depth shape {depth.shape} does not match rgb {rgb.shape[:2]}")
        if not np.issubdtype(depth.dtype, np.floating):
            raise FrameError(f"depth must be float metres, got {depth.dtype}")
        K, T = _float_array(self.K, "K"), _float_array(self.T_world_camera, "T_world_camera")
        if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise FrameError("K must be a finite (3, 3) intrinsics matrix with fx, fy > 0")
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise FrameError("T_world_camera must be a finite (4, 4) matrix")
        check_rigid_transform(T, "T_world_camera", error=TransformError)
        if rgb.shape[0] * rgb.shape[1] > LIMITS.max_pixels:
            raise FrameError(f"frame of {rgb.shape[1]} x {rgb.shape[0]} pixels exceeds {LIMITS.max_pixels} pixels")
        object.__setattr__(self, "rgb", rgb)
        object.__setattr__(self, "depth", depth.astype(np.float32, copy=False))
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_world_camera", T)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) in pixels."""
        return self.depth.shape  # type: ignore[return-value]


# --- grasp -----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GraspPair:
    """A two-finger contact pair on a planar contour, in the contour's own coordinates.

    Attributes
    ----------
    i, j : int
        Indices of the contacts among the planner's M samples on the EFD model.
    p1, p2 : ndarray, shape (2,)
        Contact points.
    n1, n2 : ndarray, shape (2,)
        Outward unit normals at the contacts.
    t1, t2 : float
        Contour parameters of the contacts, in [0, 1).
    curvature1, curvature2 : float
        Signed curvature at the contacts (positive on convex parts), 1 / contour units.
    score : float
        Antipodality cost ``A² + (π − B)²`` of Algorithm 1 (lower is better), radians².
    force_closure : bool
        Whether the pair is force-closure under the planner's Coulomb friction.
    margin_rad : float
        Friction-cone margin: ``atan(μ)`` minus the larger angle between the joining line
        and an inward normal; positive iff force-closure.
    width : float
        Distance between the contacts.
    """

    i: int
    j: int
    p1: np.ndarray
    p2: np.ndarray
    n1: np.ndarray
    n2: np.ndarray
    t1: float
    t2: float
    curvature1: float
    curvature2: float
    score: float
    force_closure: bool
    margin_rad: float = float("nan")
    width: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary of all fields."""
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True, eq=False)
class ObjectObservation:
    """What perception reports about one object in one frame.

    Attributes
    ----------
    color : str
        Colour preset name (or ``"custom"``).
    centroid : ndarray, shape (3,)
        The 3D point seen at the mask's pixel centroid (the paper's definition).
    mask : ndarray, shape (H, W), bool
    contour_px : ndarray, shape (N, 2)
        Outer contour in pixels (x = column, y = row).
    grasp : GraspPair or None
        The planned grasp in pixel coordinates.
    grasp_points : ndarray, shape (2, 3)
        The two contacts lifted to 3D.
    pose : ndarray, shape (4, 4) or None
        Model pose from correspondence grouping, if a model was given.
    frame : str
        ``"camera"`` (optical frame: x right, y down, z forward) or ``"world"``.
    extra : dict
        Diagnostics (e.g. ``cloud_centroid``, ``n_components``, ``fitness``).
    """

    color: str
    centroid: np.ndarray
    mask: np.ndarray
    contour_px: np.ndarray
    grasp: GraspPair | None
    grasp_points: np.ndarray
    pose: np.ndarray | None = None
    frame: str = "camera"
    T_world_camera: np.ndarray = field(default_factory=lambda: np.eye(4))
    extra: dict[str, Any] = field(default_factory=dict)

    def state9(self) -> np.ndarray:
        """The object part of the paper's eq. 4: ``[centroid, grasp_point_1, grasp_point_2]``, shape (9,)."""
        return np.concatenate([np.asarray(self.centroid, float), np.asarray(self.grasp_points, float).ravel()])

    def to_world(self) -> ObjectObservation:
        """Return this observation with 3D quantities mapped to the world by ``T_world_camera``."""
        if self.frame == "world":
            return self
        T = np.asarray(self.T_world_camera, float)
        R, t = T[:3, :3], T[:3, 3]
        extra = dict(self.extra)
        if "cloud_centroid" in extra and extra["cloud_centroid"] is not None:
            extra["cloud_centroid"] = R @ np.asarray(extra["cloud_centroid"], float) + t
        return replace(
            self,
            centroid=R @ np.asarray(self.centroid, float) + t,
            grasp_points=np.asarray(self.grasp_points, float) @ R.T + t,
            pose=None if self.pose is None else T @ self.pose,
            frame="world",
            extra=extra,
        )


# --- motion ----------------------------------------------------------------------------


#: Names of the paper's 9-D object state (eq. 4): centroid, grasp point 1, grasp point 2.
GRASP_STATE_NAMES: tuple[str, ...] = tuple(f"obj_{part}_{axis}" for part in ("c", "g1", "g2") for axis in "xyz")


def default_context_names(k: int) -> tuple[str, ...]:
    """``obj_c_x .. obj_g2_z`` for the paper's 9-D grasp state, else ``obj_0 .. obj_{k-1}``."""
    return GRASP_STATE_NAMES if k == len(GRASP_STATE_NAMES) else tuple(f"obj_{i}" for i in range(k))


def default_joint_names(n: int) -> tuple[str, ...]:
    """``q1 .. qn``."""
    return tuple(f"q{j}" for j in range(1, n + 1))


def _channel_names(names: Any, count: int, what: str, default: tuple[str, ...]) -> tuple[str, ...]:
    if names is None:
        return default
    if isinstance(names, str) or not all(isinstance(n, str) and n for n in names):
        raise DemonstrationError(f"{what} must be a sequence of non-empty strings, got {names!r}")
    names = tuple(names)
    if len(names) != count:
        raise DemonstrationError(f"{what} has {len(names)} names for {count} dims")
    return names


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One demonstration: k context dims (object or task parameters) and n trajectory dims.

    The state trajectory is ``y_t = [context_1..k, joints_1..n]`` (the paper's eq. 4 with the
    9-D grasp state ``[centroid, grasp point 1, grasp point 2]`` and 7 joints is one case).

    Attributes
    ----------
    t : ndarray, shape (T,)
        Time stamps in seconds.
    object_state : ndarray, shape (k,) or (T, k)
        The context: constant over the demonstration or per step; k >= 0.
    joints : ndarray, shape (T, n)
        Trajectory dims (arm joint angles in radians, or any recorded channel); n >= 1.
    extra : dict of str to ndarray (T, m)
        Further recorded signals (end-effector position, gripper, ...); not model dims.
    meta : dict
        JSON-serializable description (object, pose, seed, source, ...).
    context_names, joint_names : tuple of str
        Channel names, unique across both; default :func:`default_context_names` and
        :func:`default_joint_names`.
    """

    t: np.ndarray
    object_state: np.ndarray
    joints: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    context_names: tuple[str, ...] | None = None
    joint_names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        t = as_real_array(self.t, "t", error=DemonstrationError, finite=False)
        joints = as_real_array(self.joints, "joints", error=DemonstrationError, finite=False)
        obj = as_real_array(self.object_state, "object_state", error=DemonstrationError, finite=False)
        if t.ndim != 1 or joints.ndim != 2 or joints.shape[0] != t.shape[0]:
            raise DemonstrationError(f"t {t.shape} and joints {joints.shape} disagree on the number of steps")
        if joints.shape[1] < 1:
            raise DemonstrationError(f"joints must hold at least one trajectory dim, got shape {joints.shape}")
        if obj.ndim not in (1, 2) or (obj.ndim == 2 and obj.shape[0] != t.shape[0]):
            raise DemonstrationError(f"object_state must have shape (k,) or ({t.shape[0]}, k), got {obj.shape}")
        k, n = obj.shape[-1], joints.shape[1]
        context_names = _channel_names(self.context_names, k, "context_names", default_context_names(k))
        joint_names = _channel_names(self.joint_names, n, "joint_names", default_joint_names(n))
        names = context_names + joint_names
        if len(set(names)) != len(names):
            repeated = sorted({x for x in names if names.count(x) > 1})
            raise DemonstrationError(f"channel names must be unique; repeated: {', '.join(repeated)}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "object_state", obj)
        object.__setattr__(self, "context_names", context_names)
        object.__setattr__(self, "joint_names", joint_names)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return float(self.t[-1] - self.t[0])

    @property
    def n_context(self) -> int:
        """k, the number of context dims."""
        return int(self.object_state.shape[-1])

    @property
    def dim_names(self) -> tuple[str, ...]:
        """Names of the k + n dims of :meth:`as_array`, context first."""
        return (*self.context_names, *self.joint_names)  # type: ignore[misc]

    def as_array(self) -> np.ndarray:
        """The state trajectory y_t stacked as shape (T, k + n) (paper eq. 4), context first."""
        obj = self.object_state
        if obj.ndim == 1:
            obj = np.broadcast_to(obj, (self.t.shape[0], obj.shape[0]))
        return np.hstack([obj, self.joints])


# --- symbols and planning --------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Transition:
    """One option execution (s, o, r, s′) in a continuous-state option domain.

    Attributes
    ----------
    s, s_next : ndarray, shape (n,)
        State before and after the option.
    option : str
    reward : float
        Sum of primitive rewards while the option ran.
    done : bool
        Whether s_next is terminal (goal reached).
    """

    s: np.ndarray
    option: str
    reward: float
    s_next: np.ndarray
    done: bool


@dataclass(frozen=True)
class Outcome:
    """One probabilistic outcome of an abstract operator.

    ``add`` symbols become true, ``delete`` symbols become false; probabilities of an
    operator's outcomes sum to at most 1 (the remainder is "nothing happens"/failure).
    """

    probability: float
    add: frozenset[str]
    delete: frozenset[str]
    reward: float = 0.0


@dataclass(frozen=True)
class Operator:
    """An abstract (propositional) operator learned for one partitioned option.

    ``precondition`` is a conjunction of symbols that must hold; applying the operator
    draws one of ``outcomes``.
    """

    name: str
    option: str
    precondition: frozenset[str]
    outcomes: tuple[Outcome, ...]
    partition: int = -1


@dataclass(frozen=True)
class PlanningProblem:
    """A propositional planning task: symbols, operators, initial state and goal conjunction."""

    name: str
    predicates: tuple[str, ...]
    operators: tuple[Operator, ...]
    init: frozenset[str]
    goal: frozenset[str]
