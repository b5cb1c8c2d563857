"""Benchmark: recognising the partner's primitive and target early, from the chest camera's glove track.

Watched motions (:func:`kinesym.collab.watch.watch_motions`): the articulated human performs
reach / place / offer / take / idle at seeded tables (speeds 0.6–1.6x, pauses), the chest camera
renders 160×120 RGB-D at 15 Hz and perception finds the orange glove. ``--train`` motions per
primitive (seed 1) fit :class:`~kinesym.collab.recognition.PartnerRecognizer`; ``--test`` motions
per primitive with another seed (2) are held out. Measured in one run:

- accuracy (primitive and target both right) per observed fraction 0.1 … 1.0, per primitive;
- median CPU ms per frame of ``update`` while a movement is in progress (``time.thread_time``),
  the median of ``--rounds`` interleaved rounds with the unbatched variant below;
- the peer, a nearest-neighbour classifier of our own (DTW-free): each hypothesis (primitive,
  target) is scored by the smallest mean squared distance between the observed frames and a
  training motion of that primitive resampled at the same times since the detected onset and
  shifted by the difference of the targets; same onset detector, same frames, same answer rule;
- the same recogniser with one :func:`~kinesym.promp.estimate_phase` call per hypothesis instead
  of the batched :func:`~kinesym.promp.phase_batch.estimate_phases` (answers identical; cost ratio).

Watching is the slow part (~0.1 s of CPU a frame); ``--cache DIR`` keeps the watched motions.
BLAS is pinned to one thread. Prints ONE JSON line.

    .venv/bin/python benchmarks/recognition_bench.py [--train 12] [--test 10] [--cache DIR]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from kinesym.collab import recognition as recognition_module  # noqa: E402
from kinesym.collab.motion_onset import OnsetDetector, first_movement  # noqa: E402
from kinesym.collab.recognition import PartnerRecognizer  # noqa: E402
from kinesym.collab.recognition_eval import evaluate, evaluate_recognizer  # noqa: E402
from kinesym.collab.watch import cached_watch  # noqa: E402
from kinesym.promp import estimate_phase  # noqa: E402
from kinesym.sim.partner_primitives import NO_TARGET, TARGET_KIND  # noqa: E402
from kinesym.sim.partner_watch import WatchedMotion  # noqa: E402


def watched(n: int, seed: int, cache: Path | None) -> tuple[list[WatchedMotion], float]:
    """Watched motions (from the cache if it has them) and the CPU seconds spent getting them."""
    c0 = time.process_time()
    motions = cached_watch(n, seed, cache)
    return motions, time.process_time() - c0


class NearestNeighbour:
    """The peer: nearest training motion, time-aligned at the detected onset, shifted to the target."""

    def __init__(self, train: list[WatchedMotion]) -> None:
        self.segments: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        for m in train:
            i0 = first_movement(m.t, m.glove)
            if i0 is None:
                continue
            keep = (np.arange(len(m.t)) >= i0) & ~np.isnan(m.glove[:, 0])
            kind = TARGET_KIND[m.primitive]
            g = np.zeros(3) if kind is None else m.targets.of_kind(kind).get(m.target)
            if g is None:
                continue
            self.segments.setdefault(m.primitive, []).append((m.t[keep] - m.t[i0], m.glove[keep], g))

    def start(self, m: WatchedMotion):  # noqa: ANN201 - the evaluate() protocol
        hyps = []
        for name in self.segments:
            kind = TARGET_KIND[name]
            cands = {NO_TARGET[name]: np.zeros(3)} if kind is None else m.targets.of_kind(kind)
            hyps += [(name, target, g) for target, g in cands.items()]
        det, frames = OnsetDetector(), {"t": [], "y": [], "prev": None}

        def step(t: float, glove: np.ndarray | None) -> tuple[str | None, str | None, bool]:
            event = det.push(t, glove)
            row = np.full(3, np.nan) if glove is None else glove
            if event == "start":
                frames["t"], frames["y"] = [det.t0_s], [frames["prev"]]
            frames["prev"] = row
            if not det.moving:
                return None, None, False
            frames["t"].append(t)
            frames["y"].append(row)
            y = np.array(frames["y"])
            ok = ~np.isnan(y[:, 0])
            if ok.sum() < 2:
                return None, None, True
            el = np.array(frames["t"])[ok] - det.t0_s
            best, answer = np.inf, (None, None)
            for name, target, g in hyps:
                for ts, ys, gs in self.segments[name]:
                    ref = np.stack([np.interp(el, ts, ys[:, k]) for k in range(3)], axis=1) + (g - gs)
                    d = float(np.mean(np.sum((y[ok] - ref) ** 2, axis=1)))
                    if d < best:
                        best, answer = d, (name, target)
            return answer[0], answer[1], True

        return step


def one_by_one(models, dims, times, sets, **kwargs):  # noqa: ANN001, ANN201 - estimate_phases' signature
    """The unbatched search: one estimate_phase per model."""
    return [estimate_phase(m, dims, times, v, **kwargs) for m, v in zip(models, sets, strict=True)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=int, default=12, help="watched motions per primitive to fit on (>= 10)")
    ap.add_argument("--test", type=int, default=10, help="held-out watched motions per primitive")
    ap.add_argument("--cache", type=Path, default=None, help="directory keeping the watched motions")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved timing rounds (median of their medians)")
    args = ap.parse_args()
    train, cpu_train = watched(args.train, 1, args.cache)
    test, cpu_test = watched(args.test, 2, args.cache)
    c0 = time.process_time()
    rec = PartnerRecognizer().fit(train)
    fit_s = time.process_time() - c0
    peer = evaluate(NearestNeighbour(train).start, test)
    batched = recognition_module.estimate_phases
    ours_ms, single_ms = [], []
    for _ in range(args.rounds):  # interleaved, so both variants see the same machine load
        ours = evaluate_recognizer(rec, test)
        recognition_module.estimate_phases = one_by_one
        try:
            single = evaluate_recognizer(rec, test)
        finally:
            recognition_module.estimate_phases = batched
        ours_ms.append(ours.ms_per_frame)
        single_ms.append(single.ms_per_frame)
    ours = replace(ours, ms_per_frame=float(np.median(ours_ms)))
    single = replace(single, ms_per_frame=float(np.median(single_ms)))
    print(json.dumps({
        "benchmark": "recognition",
        "motions": {"train_per_primitive": args.train, "test_per_primitive": args.test, "frame_hz": 15,
                    "camera_px": [160, 120], "watch_cpu_s_per_frame": round(
                        (cpu_train + cpu_test) / max(1, sum(len(m.t) for m in train + test)), 4)
                    if cpu_train + cpu_test > 1.0 else "cached"},
        "recognition": ours.accuracy,
        "recognition_ms_per_frame": round(ours.ms_per_frame, 3),
        "ms_wall_per_frame": round(ours.ms_wall_per_frame, 3),
        "by_primitive_at_0.5": {p: d["0.5"] for p, d in ours.by_primitive.items()},
        "primitive_only": ours.primitive_accuracy,
        "fit_cpu_s": round(fit_s, 3),
        "peer_nearest_neighbour": {"recognition": peer.accuracy, "ms_per_frame": round(peer.ms_per_frame, 3)},
        "ratio_ms_ours_over_peer": round(ours.ms_per_frame / peer.ms_per_frame, 3),
        "ms_per_frame_rounds": [round(v, 3) for v in ours_ms],
        "unbatched_phase_search": {"ms_per_frame": round(single.ms_per_frame, 3),
                                   "ms_per_frame_rounds": [round(v, 3) for v in single_ms],
                                   "same_accuracy": single.accuracy == ours.accuracy,
                                   "ratio_ms_batched_over_unbatched": round(ours.ms_per_frame / single.ms_per_frame, 3)},
        "accuracy_at_0.5_ours_minus_peer": round(ours.accuracy["0.5"] - peer.accuracy["0.5"], 4),
        "machine": "2 cores shared with 7 other engineers' jobs (loaded)",
    }))


if __name__ == "__main__":
    main()
