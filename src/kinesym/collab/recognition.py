"""Recognising what the partner is doing, early: one ProMP per primitive, phase estimation per frame.

Maeda et al., "Phase estimation for fast action recognition and trajectory generation in
human–robot collaboration", IJRR 36(13–14), 2017, §3–5, with the partner's primitives of
:mod:`kinesym.sim.partner_primitives`:

* **Models.** One :class:`~kinesym.promp.ProMP` per primitive over the glove's xyz as the
  chest camera sees it, learned from watched motions cut at the detected onset
  (:mod:`kinesym.collab.motion_onset`) up to the hand's arrival. A primitive with a target
  kind (reach → object, place → tray, take → the robot's held-out object) has three more
  dims, the target's xyz, constant over the motion (``frame="context"``): the weight
  covariance holds how the path depends on where the target is, and conditioning on a
  candidate (``condition(target dims, xyz, phase 0)``, the paper's eq. 5–6) gives its model.
  *Why context dims:* objects and trays stand somewhere else at every table, so there is no
  fixed set of targets to learn one model each for. The alternative of one model of the
  glove in the target's frame (``frame="target"``, the path translated by the target) was
  measured on the same held-out watched motions: 0.80 against 0.92 right at half the motion,
  reach 0.2 against 0.6 — the translated starts scatter as widely as the targets do.
* **Hypotheses.** :meth:`PartnerRecognizer.reset` takes the candidate targets
  (:class:`~kinesym.sim.partner_primitives.TableTargets`); every (primitive, target) pair is a
  hypothesis with its own conditioned ProMP, computed once there.
* **Per frame.** While a movement is in progress, the speed and phase of every hypothesis
  come from one batched phase search (:func:`~kinesym.promp.phase_batch.estimate_phases`, the
  likelihood of eq. 14–16 over candidate speeds), and the posterior over hypotheses is Bayes'
  rule with the speed integrated out under a log-normal prior learned from the motions'
  durations (:mod:`kinesym.collab.speed_prior`),

      P(p, g | y_1:n) ∝ P(p) P(g | p) ∫ N(y_1:n | H(alpha) mu_pg, H Sigma_pg H^T + R) p(alpha | p) d alpha,

  with a prior ``P(p)`` over primitives (uniform by default) shared evenly among a
  primitive's targets. The most probable hypothesis is conditioned on the observations at
  their phases (:func:`~kinesym.promp.online.condition_on_estimate`); its mean at
  ``t + horizon_s`` is the predicted hand position (the safety monitor's look-ahead).

Nothing recognised (no movement yet, or too few frames of it) is a :class:`Recognition` with
``primitive=None`` whose ``predicted_hand`` is the glove where it was last seen.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from kinesym.collab.motion_onset import ONSET_M, OnsetDetector, first_movement
from kinesym.collab.speed_prior import phase_at, speed_marginal, speed_prior
from kinesym.errors import (
    InvalidParameterError,
    KinesymError,
    ModelNotFittedError,
    PhaseEstimationError,
)
from kinesym.promp import PhaseEstimate, ProMP
from kinesym.promp.online import condition_on_estimate
from kinesym.promp.phase_batch import estimate_phases
from kinesym.sim.partner_primitives import NO_TARGET, PRIMITIVES, TARGET_KIND, TableTargets
from kinesym.sim.partner_watch import WatchedMotion

GLOVE_DIMS = ("glove_x", "glove_y", "glove_z")
TARGET_DIMS = ("target_x", "target_y", "target_z")
#: How a primitive with a target kind is modelled: the glove in the target's frame (translated by
#: the target), or world glove dims plus the target's xyz as three context dims.
FRAMES = ("target", "context")
#: Perception noise variance added to each model's Sigma_y for a glove or target position (m^2;
#: 5 mm std). Sigma_y itself is learned from camera-watched motions, so it already holds most of
#: the glove's perception scatter; on held-out watched motions 2.5e-5 beat 1e-4 and 4e-4.
OBS_NOISE = 2.5e-5
#: Speed factors searched, relative to a model's mean duration (the partner moves at 0.6–1.6×
#: nominal; the onset detector's delay widens the spread of segment durations).
SPEEDS = (0.45, 2.0)
#: How far ahead the hand is predicted (s).
HORIZON_S = 0.5
#: Frames of a movement needed before anything is recognised (the start frame and one more).
MIN_FRAMES = 2
MIN_MOTIONS = 2
#: Speed candidates of the phase search: coarse grid and refinement (11/5 matched 21/7 in
#: :mod:`kinesym.promp.phase_estimation`'s measurements; 17 likelihoods per hypothesis and frame).
N_GRID, N_REFINE = 11, 5


@dataclass(frozen=True)
class Hypothesis:
    """One (primitive, target) pair at one frame: its probability, phase and speed."""

    primitive: str
    target: str
    probability: float
    phase: float
    speed: float
    log_likelihood: float


@dataclass(frozen=True)
class Recognition:
    """What the partner is doing at time ``t`` (see the module docstring).

    Attributes
    ----------
    t : float
        Frame time (s).
    primitive, target : str or None
        The most probable hypothesis (None: nothing recognised).
    posterior : dict of str to float
        Probability per primitive (its targets summed); sums to 1. The prior when nothing is recognised.
    phase, speed : float
        Phase in [0, 1] and speed factor of the most probable hypothesis (NaN if none).
    predicted_hand : ndarray, shape (3,)
        Expected glove position at ``t + horizon_s`` (world, m); NaN before the glove was seen.
    horizon_s : float
    moving : bool
        Whether a movement of the hand is in progress.
    t0_s : float
        Detected start of the current movement (s; NaN before any).
    hypotheses : tuple of Hypothesis
        Every hypothesis, most probable first (empty if nothing recognised).
    """

    t: float
    primitive: str | None
    target: str | None
    posterior: dict[str, float]
    phase: float
    speed: float
    predicted_hand: np.ndarray
    horizon_s: float = HORIZON_S
    moving: bool = False
    t0_s: float = float("nan")
    hypotheses: tuple[Hypothesis, ...] = field(default=())

    @property
    def recognised(self) -> bool:
        return self.primitive is not None

    def per_primitive(self) -> dict[str, tuple[float, float]]:
        """(phase, speed) of each primitive's most probable target."""
        out: dict[str, tuple[float, float]] = {}
        for h in self.hypotheses:
            out.setdefault(h.primitive, (h.phase, h.speed))
        return out

    def to_dict(self) -> dict:
        return {"t": self.t, "primitive": self.primitive, "target": self.target, "posterior": self.posterior,
                "phase": self.phase, "speed": self.speed, "predicted_hand": self.predicted_hand.tolist(),
                "horizon_s": self.horizon_s, "moving": self.moving}


def _segment(motion: WatchedMotion) -> tuple[np.ndarray, np.ndarray] | None:
    """Times since the detected onset (n,) and glove rows (n, 3) up to the arrival; None if never detected."""
    i0 = first_movement(motion.t, motion.glove)
    if i0 is None:
        return None
    keep = (np.arange(motion.t.shape[0]) >= i0) & (motion.t <= motion.arrival_s + 1e-9)
    keep &= ~np.any(np.isnan(motion.glove), axis=1)
    if keep.sum() < 3:
        return None
    return motion.t[keep] - motion.t[i0], motion.glove[keep]


class PartnerRecognizer:
    """Online recogniser of the partner's primitive and target from the glove's camera track.

    Parameters
    ----------
    n_basis : int
        Basis functions per dim of each primitive's ProMP.
    prior : mapping of str to float, optional
        Prior probability of each primitive (normalized; default uniform).
    noise : float
        Observation noise variance of a glove or target position (m^2).
    speeds : (float, float)
        Speed factors searched by the phase estimation.
    horizon_s : float
        Look-ahead of ``predicted_hand`` (s).
    onset_m : float
        Onset threshold of :class:`~kinesym.collab.motion_onset.OnsetDetector` (m).

    Attributes
    ----------
    models_ : dict of str to ProMP
        One per primitive seen in ``fit``.
    """

    def __init__(self, n_basis: int = 6, *, prior: Mapping[str, float] | None = None, noise: float = OBS_NOISE,
                 speeds: tuple[float, float] = SPEEDS, horizon_s: float = HORIZON_S, onset_m: float = ONSET_M,
                 frame: str = "context", n_grid: int = N_GRID, n_refine: int = N_REFINE) -> None:
        if frame not in FRAMES:
            raise InvalidParameterError(f"frame must be one of {FRAMES}, got {frame!r}")
        self.frame = frame
        for name, value in (("n_grid", n_grid), ("n_refine", n_refine)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 3:
                raise InvalidParameterError(f"{name} must be an integer >= 3, got {value!r}")
        self.n_grid, self.n_refine = n_grid, n_refine
        for name, value in (("noise", noise), ("horizon_s", horizon_s), ("onset_m", onset_m)):
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < np.inf:
                raise InvalidParameterError(f"{name} must be a positive finite number, got {value!r}")
        self.n_basis = n_basis
        self.noise, self.speeds, self.horizon_s, self.onset_m = float(noise), tuple(speeds), float(horizon_s), float(onset_m)
        self.prior = None if prior is None else dict(prior)
        self.models_: dict[str, ProMP] = {}
        self._detector = OnsetDetector(onset_m=self.onset_m)
        self._hyps: list[tuple[str, str, ProMP, np.ndarray, float]] = []

    # ------------------------------------------------------------------ learning
    def fit(self, watched: Sequence[WatchedMotion]) -> PartnerRecognizer:
        """Learn one ProMP per primitive from watched motions (>= 2 each; 10 or more recommended).

        Raises
        ------
        InvalidParameterError
            No motions, an unknown primitive, or a primitive with fewer than 2 usable motions
            (the onset never detected, or the labelled target not among the motion's targets).
        """
        if not watched:
            raise InvalidParameterError("fit needs watched motions, got none")
        groups: dict[str, list[WatchedMotion]] = {}
        for m in watched:
            if not isinstance(m, WatchedMotion) or m.primitive not in PRIMITIVES:
                raise InvalidParameterError(f"fit takes WatchedMotion items of primitives {PRIMITIVES}, got {m!r:.80}")
            groups.setdefault(m.primitive, []).append(m)
        models = {}
        for name, motions in groups.items():
            kind = TARGET_KIND[name]
            arrays, times = [], []
            for m in motions:
                seg = _segment(m)
                if seg is None:
                    continue
                t, y = seg
                if kind is not None:
                    targets = m.targets.of_kind(kind)
                    if m.target not in targets:
                        continue
                    g = targets[m.target]
                    y = y - g if self.frame == "target" else np.hstack([y, np.tile(g, (y.shape[0], 1))])
                arrays.append(y)
                times.append(t)
            if len(arrays) < MIN_MOTIONS:
                raise InvalidParameterError(f"primitive {name!r}: {len(arrays)} usable watched motions of "
                                            f"{len(motions)}, need >= {MIN_MOTIONS}")
            dims = model_dims(name, self.frame)
            models[name] = ProMP(self.n_basis, dim_names=dims).fit(arrays, times=times)
        self.models_ = {n: models[n] for n in PRIMITIVES if n in models}
        self._check_prior()
        self.reset()
        return self

    def _check_prior(self) -> None:
        names = tuple(self.models_)
        raw = {n: 1.0 for n in names} if self.prior is None else dict(self.prior)
        bad = [k for k in raw if k not in names]
        vals = np.array([raw.get(n, 0.0) for n in names], dtype=float)
        if bad or not np.all(np.isfinite(vals)) or np.any(vals < 0) or vals.sum() <= 0:
            raise InvalidParameterError(f"prior must give each of {names} a finite probability >= 0, "
                                        f"not all zero, got {self.prior!r}")
        self.prior_ = dict(zip(names, vals / vals.sum(), strict=True))

    def _require_fitted(self) -> None:
        if not self.models_:
            raise ModelNotFittedError("this PartnerRecognizer is not fitted; call fit() or PartnerRecognizer.load()")

    # ------------------------------------------------------------------ online
    def reset(self, targets: TableTargets | None = None) -> PartnerRecognizer:
        """Start a new stream with these candidate targets (objects, trays, the robot's held-out object).

        A primitive whose target kind has no candidate is not a hypothesis until the next reset.
        """
        self._require_fitted()
        if targets is not None and not isinstance(targets, TableTargets):
            raise InvalidParameterError(f"targets must be TableTargets, got {type(targets).__name__}")
        targets = targets or TableTargets()
        hyps = []
        for name, model in self.models_.items():
            kind = TARGET_KIND[name]
            cands = {NO_TARGET[name]: None} if kind is None else targets.of_kind(kind)
            for target, xyz in cands.items():
                origin = np.zeros(3)
                if xyz is not None and self.frame == "target":
                    origin = xyz
                elif xyz is not None:
                    model = self.models_[name].condition(TARGET_DIMS, xyz, phases=0.0, noise=self.noise)
                hyps.append((name, target, model, origin, self.prior_[name] / len(cands)))
        self._hyps = [(n, g, m, o, float(np.log(w)) if w > 0 else -np.inf) for n, g, m, o, w in hyps]
        self._speed_prior = {n: speed_prior(m) for n, m in self.models_.items()}
        self._detector.reset()
        self._t: list[float] = []
        self._y: list[np.ndarray] = []
        self._last_seen = np.full(3, np.nan)
        self._prev_row = np.full(3, np.nan)
        self._t_prev = -np.inf
        self._last: Recognition | None = None
        return self

    def update(self, t: float, glove: np.ndarray | None) -> Recognition:
        """Take one camera frame's glove position (world, m; None or NaN = not seen) and recognise.

        Raises
        ------
        PhaseEstimationError
            ``t`` not finite or earlier than the previous frame.
        InvalidParameterError
            ``glove`` not 3 numbers (or inf).
        ModelNotFittedError
            Before ``fit``/``load``.
        """
        self._require_fitted()
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise PhaseEstimationError(f"t must be a number of seconds, got {t!r}") from None
        if not np.isfinite(t) or t < self._t_prev:
            raise PhaseEstimationError(f"frame times must be finite and non-decreasing: got {t} after {self._t_prev}")
        xyz = self._check_glove(glove)
        self._t_prev = t
        row = np.full(3, np.nan) if xyz is None else xyz
        event = self._detector.push(t, xyz)
        if event == "start":  # the movement began at the previous frame
            self._t, self._y = [self._detector.t0_s], [self._prev_row]
        self._prev_row = row
        if xyz is not None:
            self._last_seen = xyz
        if self._detector.moving or event == "end":
            self._t.append(t)
            self._y.append(row)
            rec = self._recognise(t)
            if rec is not None:
                self._last = rec
                return rec
        if self._last is not None and not self._detector.moving:  # the last movement, finished
            last = self._last
            return Recognition(t, last.primitive, last.target, last.posterior, 1.0, last.speed,
                               self._last_seen.copy(), self.horizon_s, False, self._detector.t0_s, last.hypotheses)
        return self._nothing(t)

    def _check_glove(self, glove: np.ndarray | None) -> np.ndarray | None:
        if glove is None:
            return None
        try:
            xyz = np.asarray(glove, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"glove must be 3 numbers (m) or None, got {glove!r:.60}") from None
        if xyz.shape != (3,) or np.any(np.isinf(xyz)):
            raise InvalidParameterError(f"glove must be 3 finite numbers (m), NaN or None; got {glove!r:.60}")
        return None if np.any(np.isnan(xyz)) else xyz

    def _nothing(self, t: float) -> Recognition:
        return Recognition(t, None, None, dict(self.prior_), float("nan"), float("nan"), self._last_seen.copy(),
                           self.horizon_s, self._detector.moving, self._detector.t0_s)

    def _recognise(self, t: float) -> Recognition | None:
        """Posterior over hypotheses for the current movement's frames (module docstring)."""
        y = np.array(self._y)
        n_seen = int((~np.any(np.isnan(y), axis=1)).sum())
        if n_seen < MIN_FRAMES or not self._hyps:
            return None
        times = np.array(self._t)
        t0 = self._detector.t0_s
        models = [model for _, _, model, _, _ in self._hyps]
        sets = np.stack([y - origin for _, _, _, origin, _ in self._hyps])
        estimates = estimate_phases(models, GLOVE_DIMS, times, sets, noise=self.noise, speeds=self.speeds, t0_s=t0,
                                    n_grid=self.n_grid, n_refine=self.n_refine)
        scored = []
        for (name, target, model, origin, log_prior), est in zip(self._hyps, estimates, strict=True):
            evidence, speed = speed_marginal(est, *self._speed_prior[name])
            scored.append((name, target, (model, origin), est, speed, log_prior + evidence))
        logp = np.array([s[5] for s in scored])
        if not np.isfinite(logp.max()):  # every hypothesis has prior 0 (or no finite evidence)
            return None
        post = np.exp(logp - logp.max())
        post /= post.sum()
        order = np.argsort(-post, kind="stable")
        hyps = tuple(Hypothesis(scored[i][0], scored[i][1], float(post[i]), phase_at(scored[i][2][0], scored[i][4], t - t0),
                                scored[i][4], scored[i][3].log_likelihood) for i in order)
        by_prim = {n: 0.0 for n in self.models_}
        for h in hyps:
            by_prim[h.primitive] += h.probability
        name, target, (model, origin), est, speed, _ = scored[int(order[0])]
        predicted = origin + self._predict(model, est, speed, y - origin, t)
        return Recognition(t, name, target, by_prim, hyps[0].phase, speed, predicted, self.horizon_s,
                           self._detector.moving, t0, hyps)

    def _predict(self, model: ProMP, est: PhaseEstimate, speed: float, y: np.ndarray, t: float) -> np.ndarray:
        """Mean glove position at ``t + horizon_s`` of ``model`` conditioned on the movement so far at ``speed``."""
        duration = model.duration_mean_ / speed
        at_speed = replace(est, speed=speed, duration_s=duration, phases=np.clip((np.array(self._t) - est.t0_s) / duration, 0, 1))
        try:
            post = condition_on_estimate(model, GLOVE_DIMS, y, at_speed, noise=self.noise)
        except KinesymError:
            return self._last_seen.copy()
        z = float(np.clip((t + self.horizon_s - est.t0_s) / duration, 0.0, 1.0))
        return post.mean_trajectory(np.array([z]))[0, :3]

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the recogniser as a directory: ``recognizer.json`` and one ``<primitive>.npz`` ProMP each."""
        from kinesym.collab.recognition_store import save_recognizer

        self._require_fitted()
        return save_recognizer(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> PartnerRecognizer:
        """Read a directory written by :meth:`save`; any defect raises ``ModelFileError``."""
        from kinesym.collab.recognition_store import load_recognizer

        return load_recognizer(path)


def model_dims(primitive: str, frame: str) -> tuple[str, ...]:
    """DOF names of ``primitive``'s ProMP: glove xyz, plus the target's xyz in the ``"context"`` frame."""
    return GLOVE_DIMS + (TARGET_DIMS if frame == "context" and TARGET_KIND[primitive] is not None else ())


__all__ = ["GLOVE_DIMS", "TARGET_DIMS", "Hypothesis", "PartnerRecognizer", "Recognition"]
