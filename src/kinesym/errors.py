"""The exceptions kinesym raises: one class per kind of bad input or failure.

Every error kinesym raises on purpose is a :class:`KinesymError`, so callers can catch
one base class; the CLI turns any of them into a one-line message and exit code 2.
Subclasses name *what* was wrong; the message says *where* (which demo, step, argument).
"""

from __future__ import annotations


class KinesymError(Exception):
    """Base class of every error kinesym raises deliberately."""


class InvalidParameterError(KinesymError, ValueError):
    """A constructor or function argument is out of its valid range (e.g. ``n_basis < 1``)."""


class DependencyError(KinesymError, ImportError):
    """An optional native library (Open3D, PyBullet, a planner binary) cannot be loaded."""


class ModelFileError(KinesymError):
    """A model or data file is missing, truncated, foreign, pickled or of another version."""


class OutputError(KinesymError):
    """An output cannot be written: its parent is a file or read-only, it lies on a virtual
    file system such as ``/proc``, or its extension is not a format the writer supports."""


# --- motion (promp) -------------------------------------------------------------------
class DemonstrationError(KinesymError, ValueError):
    """Demonstrations are unusable: NaN/inf, ragged dimensions, too few demos or steps."""


class RecordingError(DemonstrationError):
    """An external recording (CSV, ROS bag) cannot be imported: a missing topic or column,
    joint names not found, no messages, unsorted time stamps, an unsupported message type."""


class ConditioningError(KinesymError, ValueError):
    """A conditioning request is malformed: dims out of range, wrong value shapes, bad noise."""


class PhaseEstimationError(ConditioningError):
    """A phase/speed estimate is impossible: no observed frame, bad time stamps or speed range."""


class ModelNotFittedError(KinesymError):
    """A model method that needs learned parameters was called before ``fit``/``load``."""


# --- grasp ----------------------------------------------------------------------------
class ContourError(KinesymError, ValueError):
    """A contour is degenerate: too few points, zero area, collinear, non-finite, absurd size."""


class NoGraspFound(KinesymError):
    """No contact pair satisfies the width limits and quality threshold."""


class ContourFileError(ContourError):
    """A contour CSV or mask image is missing, unreadable, malformed or has no foreground."""


# --- perception -----------------------------------------------------------------------
class FrameError(KinesymError, ValueError):
    """An RGB-D frame is malformed: shape mismatch, wrong dtype, non-finite intrinsics, no depth."""


class TransformError(FrameError, InvalidParameterError):
    """A pose matrix is not a rigid transform (scaled, sheared, mirrored or not homogeneous)."""


class ObjectNotFound(KinesymError):
    """No pixel of the requested colour (or no valid depth on the object) in the frame."""


class RecognitionError(KinesymError):
    """Correspondence grouping could not register the model to the scene."""


# --- simulation -----------------------------------------------------------------------
class SimulationError(KinesymError):
    """The physics world could not be built or stepped (missing URDF, bad placement)."""


class UnreachableTarget(KinesymError):
    """Inverse kinematics cannot bring the end effector to the requested pose."""


class PlacementOffTable(InvalidParameterError, UnreachableTarget):
    """An object placement is not on the table (so also out of the robot's reach)."""


# --- symbols and planning -------------------------------------------------------------
class DomainError(KinesymError, ValueError):
    """An unknown domain, an unavailable option, or a state of the wrong shape."""


class DataSetError(KinesymError, ValueError):
    """An option data set is malformed: NaN, shape mismatch, unknown domain or options."""


class PlanningError(KinesymError):
    """A planner failed to run or the goal is unreachable in the learned model."""


class PlanFileError(ModelFileError, PlanningError):
    """A plan file is unreadable or names an action that the problem does not have."""


class UnsolvableGoal(PlanningError):
    """The goal cannot be reached from the initial abstract state under the learned model."""
