"""Running ``kinesym`` in a child process and measuring it: exit code, stderr lines (at the file
descriptor, so a native library's noise counts), peak RSS of that child (``os.wait4``) and wall time.

``run_cases`` runs several command lines in one child (one interpreter start for many cases):
each case's stderr is captured at fd 2 separately and its wall time measured; the child's peak
RSS bounds every case's.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

KINESYM = Path(sys.executable).with_name("kinesym")
#: Per-case ceilings of the hostile-input contract: peak RSS, CPU seconds (the machine may be loaded:
#: wall time is only bounded loosely, as a hang guard).
MAX_RSS_MB = 500.0
MAX_SECONDS = 10.0
MAX_WALL_SECONDS = 60.0
#: (label, peak RSS MB, seconds) of every measured case, for the session summary.
MEASURED: list[tuple[str, float, float]] = []


@dataclass
class Child:
    code: int
    err: list[str]
    out: str
    rss_mb: float
    seconds: float
    cpu_seconds: float = 0.0


def _hwm_mb(pid: int) -> float:
    """The process's own peak RSS since its ``exec`` (``VmHWM``), 0 once it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _peak_mb(usage_mb: float, polled_mb: float, parent_peak_mb: float) -> float:
    """The child's own peak RSS.

    A child's ``ru_maxrss`` is at least its parent's peak RSS when it was spawned (the kernel
    carries the pre-``exec`` address space's high-water mark over), so in a long test session it
    reads the session's peak. Above that it is the child's own; otherwise the child's own
    high-water mark, polled from ``/proc`` while it ran, is the figure.
    """
    return usage_mb if usage_mb > parent_peak_mb + 1.0 else polled_mb


def _wait(p: subprocess.Popen, timeout: float) -> tuple[int, float]:
    import resource

    parent_peak = getattr(p, "parent_peak_mb", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    deadline = time.monotonic() + timeout
    polled = 0.0
    while True:
        polled = max(polled, _hwm_mb(p.pid))
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid:
            p.returncode = os.waitstatus_to_exitcode(status)
            return p.returncode, _peak_mb(usage.ru_maxrss / 1024.0, polled, parent_peak)
        if time.monotonic() > deadline:
            p.kill()
            _, status, usage = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(status)
            return -9, _peak_mb(usage.ru_maxrss / 1024.0, polled, parent_peak)
        time.sleep(0.005)


def start(argv, cwd) -> subprocess.Popen:
    import resource

    parent_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    p = subprocess.Popen([str(KINESYM), *map(str, argv)], cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    p.parent_peak_mb = parent_peak
    return p


def finish(p: subprocess.Popen, t0: float, timeout: float = 120.0) -> Child:
    """Wait for ``p`` (killed after ``timeout`` s), collecting its output and rusage."""
    import threading

    chunks: dict[str, bytes] = {}

    def drain(name, stream):
        chunks[name] = stream.read()

    threads = [threading.Thread(target=drain, args=(n, s)) for n, s in (("out", p.stdout), ("err", p.stderr))]
    for t in threads:
        t.start()
    code, rss = _wait(p, timeout)
    for t in threads:
        t.join()
    err = [line for line in chunks["err"].decode(errors="replace").splitlines() if line.strip()]
    return Child(code, err, chunks["out"].decode(errors="replace"), rss, time.monotonic() - t0)


def run(argv, cwd, *, timeout: float = 120.0) -> Child:
    """Run ``kinesym argv`` to its end."""
    t0 = time.monotonic()
    return finish(start(argv, cwd), t0, timeout)


def signal_when(argv, cwd, ready, signum: int, *, timeout: float = 300.0) -> Child:
    """Run ``kinesym argv``, send ``signum`` as soon as ``ready()`` is true, and wait for the end."""
    t0 = time.monotonic()
    p = start(argv, cwd)
    while p.poll() is None and not ready() and time.monotonic() - t0 < timeout:
        time.sleep(0.05)
    if p.poll() is None:
        p.send_signal(signum)
    return finish(p, t0, timeout)


_RUNNER = r"""
import json, os, sys, tempfile, time
sys.argv[0] = "kinesym"
from kinesym.cli import main
cases = json.loads(sys.stdin.read())
with open(os.devnull, "w") as null:  # warm-up: the imports every command pays once are not a case's
    saved_out, sys.stdout = sys.stdout, null
    main(["info"])
    sys.stdout = saved_out
for argv in cases:
    with tempfile.TemporaryFile() as err:
        saved = os.dup(2)
        os.dup2(err.fileno(), 2)
        t0, c0 = time.monotonic(), time.process_time()
        try:
            try:
                code = main(argv)
            except SystemExit as exc:
                code = exc.code
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
        seconds, cpu = time.monotonic() - t0, time.process_time() - c0
        err.seek(0)
        lines = [l for l in err.read().decode(errors="replace").splitlines() if l.strip()]
    print(json.dumps({"code": code, "err": lines, "seconds": seconds, "cpu": cpu}), flush=True)
"""


def run_cases(cases: list[list[str]], cwd, *, timeout: float = 120.0) -> tuple[list[Child], float]:
    """Run each command line of ``cases`` in one child; returns per-case results and the child's peak RSS (MB).

    A case that hangs makes the child time out: the cases after it are reported as exit -9.
    """
    import resource

    t0 = time.monotonic()
    parent_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    p = subprocess.Popen([sys.executable, "-c", _RUNNER], cwd=cwd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.parent_peak_mb = parent_peak
    p.stdin.write(json.dumps([[str(a) for a in argv] for argv in cases]).encode())
    p.stdin.close()
    child = finish(p, t0, timeout)
    results = []
    for line in child.out.splitlines():
        doc = json.loads(line)
        results.append(Child(doc["code"], doc["err"], "", child.rss_mb, doc["seconds"], doc["cpu"]))
    results += [Child(-9, ["(timed out)"], "", child.rss_mb, timeout)] * (len(cases) - len(results))
    return results, child.rss_mb


def sigterm_handler_for_tests():
    """The CLI's SIGTERM handler (raises like Ctrl-C), for in-process runs."""
    from kinesym.cli import _raise_terminated

    return signal.signal(signal.SIGTERM, _raise_terminated)
