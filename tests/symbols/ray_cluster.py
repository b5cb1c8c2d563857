"""A real two-node Ray cluster on this machine, for tests (each node its own process group).

``ray start --head --block`` and ``ray start --address … --block`` each run under ``setsid``
with their own temp dir; :meth:`LocalCluster.stop` signals exactly those two process groups
(never ``ray stop``, which would end every Ray process on the machine, other users' included).
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def ray_executable() -> str | None:
    """The ``ray`` command next to this interpreter (or on PATH)."""
    here = Path(sys.executable).with_name("ray")
    return str(here) if here.is_file() else shutil.which("ray")


class LocalCluster:
    """Head node + one worker node, ``num_cpus`` each, started with ``ray start --block``.

    Parameters
    ----------
    root : Path
        Where the nodes' logs go (their temp dirs are in a short directory under /tmp).
    env : dict, optional
        Environment of the nodes (so their workers import the same kinesym).
    """

    def __init__(self, root: Path, *, num_cpus: int = 1, env: dict[str, str] | None = None) -> None:
        self.root, self.num_cpus = Path(root), int(num_cpus)
        # Ray >= 2.61 authenticates every cluster with a token: a fresh one for this cluster alone,
        # given to its nodes and (through :meth:`client_env`) to the driver; nothing is written to ~/.ray
        self.token = secrets.token_hex(32)
        self.env = {**(os.environ if env is None else env), **self.client_env()}
        # Ray's socket paths must stay under 107 bytes: the nodes' temp dirs go in a short /tmp dir
        self.temp_root = Path(tempfile.mkdtemp(prefix="kray-"))
        self.port = _free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.procs: list[subprocess.Popen] = []
        #: Process-group ids of the nodes started (each node's ``setsid`` leader).
        self.groups: list[int] = []

    def client_env(self) -> dict[str, str]:
        """Environment variables a driver needs to connect to this cluster."""
        return {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": self.token}

    def _start(self, name: str, args: list[str]) -> None:
        temp = self.temp_root / name
        temp.mkdir(parents=True, exist_ok=True)
        self.root.mkdir(parents=True, exist_ok=True)
        log = open(self.root / f"{name}.log", "wb")  # noqa: SIM115 - kept open while the node runs
        cmd = [ray_executable() or "ray", "start", *args, f"--num-cpus={self.num_cpus}", f"--temp-dir={temp}",
               "--disable-usage-stats", "--block"]
        self.procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                           start_new_session=True))
        self.groups.append(self.procs[-1].pid)

    def start(self, timeout_s: float = 90.0) -> None:
        """Start both nodes and wait until two nodes are alive (RuntimeError otherwise)."""
        import ray

        self._start("head", ["--head", f"--port={self.port}", "--include-dashboard=false"])
        self._wait_port(timeout_s)
        self._start("node", [f"--address={self.address}"])
        saved = {k: os.environ.get(k) for k in self.client_env()}
        os.environ.update(self.client_env())
        ray.init(address=self.address, log_to_driver=False)
        try:
            deadline = time.monotonic() + timeout_s
            while sum(n["Alive"] for n in ray.nodes()) < 2:
                if time.monotonic() > deadline or any(p.poll() is not None for p in self.procs):
                    raise RuntimeError(f"the second Ray node did not join: {self.log('node')[-800:]}")
                time.sleep(0.5)
        finally:
            ray.shutdown()
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def _wait_port(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.procs[0].poll() is not None:
                raise RuntimeError(f"the Ray head did not start: {self.log('head')[-800:]}")
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=1.0):
                    return
            except OSError:
                time.sleep(0.3)
        raise RuntimeError("the Ray head's port did not open in time")

    def log(self, name: str) -> str:
        path = self.root / f"{name}.log"
        return path.read_text(errors="replace") if path.is_file() else ""

    def stop(self, timeout_s: float = 20.0) -> None:
        """SIGTERM each node's own process group, then SIGKILL what is left of it; wait until gone."""
        for pgid in reversed(self.groups):
            _signal_group(pgid, signal.SIGTERM)
        self._wait_gone(timeout_s)
        for pgid in self.groups:
            if _group_alive(pgid):
                _signal_group(pgid, signal.SIGKILL)
        self._wait_gone(timeout_s)
        shutil.rmtree(self.temp_root, ignore_errors=True)

    def _wait_gone(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while self.alive() and time.monotonic() < deadline:
            for proc in self.procs:
                proc.poll()  # reap the group leaders
            time.sleep(0.2)

    def alive(self) -> bool:
        """Whether any process of either node's group is still running."""
        return any(_group_alive(g) for g in self.groups)


def _signal_group(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except ProcessLookupError:
        pass


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's group: not ours
        return False
    # a zombie leader keeps the group "alive" until reaped
    return True
