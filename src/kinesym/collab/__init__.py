"""kinesym.collab — the collaborative table above the skills: the partner, its recognised primitives.

* :mod:`~kinesym.collab.watch` — watched partner motions: the articulated human performs a
  primitive, the chest camera finds the glove (:class:`~kinesym.sim.partner_watch.WatchedMotion`).
* :mod:`~kinesym.collab.recognition` — :class:`PartnerRecognizer`: one ProMP per primitive,
  per-frame phase and speed, the posterior over primitives and targets, the hand 0.5 s ahead.
* :mod:`~kinesym.collab.motion_onset` — where a movement starts (phase 0) and ends in the glove track.
* :mod:`~kinesym.collab.speed_prior` — the speed factor's prior, integrated out of a hypothesis' evidence.
* :mod:`~kinesym.collab.recognition_store` — the recogniser as a directory of JSON + ProMP files.
* :mod:`~kinesym.collab.recognition_eval` — accuracy against the fraction of the motion observed.
"""
