"""kinesym.collab — the collaborative table above the skills: the partner, its recognised primitives.

* :mod:`~kinesym.collab.watch` — watched partner motions: the articulated human performs a
  primitive, the chest camera finds the glove (:class:`~kinesym.sim.partner_watch.WatchedMotion`).
* :mod:`~kinesym.collab.recognition` — :class:`PartnerRecognizer`: one ProMP per primitive,
  per-frame phase and speed, the posterior over primitives and targets, the hand 0.5 s ahead.
* :mod:`~kinesym.collab.recognition_eval` — accuracy against the fraction of the motion observed.
"""
