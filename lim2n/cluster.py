"""Ray, imported on first use: joining a local runtime or a cluster, for the benchmark's
episodes (:mod:`lim2n.bench.ray_runner`) and training seeds (:mod:`lim2n.policies.seeds`).

Ray comes with the ``ray`` extra (``pip install 'lim2n[ray]'``); nothing here imports it at
module load.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

CLIENT_TRIES = 3
"""How often a ``ray://`` join is tried when the Ray Client server's process for this
client dies at start (its error names one of :data:`CLIENT_SERVER_DIED`)."""
CLIENT_SERVER_DIED = ("Starting Ray client server failed", "psutil.ZombieProcess")
"""What Ray's error says when that process died: its own message, or psutil's ZombieProcess,
raised in the proxier when it reads the dead child's command line."""


class RemoteError(RuntimeError):
    """A Ray task failed for good (its worker or node lost more often than the retries, or
    an object lost); what finished before is kept."""


def import_ray() -> Any:
    """The ``ray`` module, or an ImportError that says what to install."""
    try:
        return importlib.import_module("ray")
    except ImportError as exc:
        raise ImportError("--ray needs Ray: pip install 'lim2n[ray]'") from exc


def connect(address: str, workers: int) -> tuple[Any, bool]:
    """Ray, started for this run, and whether this call started it: ``local`` starts a Ray
    runtime on this machine with ``workers`` CPUs; ``auto``, ``HOST:PORT`` or
    ``ray://HOST:PORT`` (Ray Client) joins a running cluster. Already connected (a caller's
    ``ray.init``): Ray as it is."""
    ray = import_ray()
    if ray.is_initialized():
        return ray, False
    check_address(address)
    tries = CLIENT_TRIES if address.startswith("ray://") else 1
    attempt = 1
    while True:
        try:
            _init(ray, address, workers)
            return ray, True
        except Exception as exc:  # Ray raises many kinds here (auth, gRPC, version, ...)
            # A failed ray.init("ray://...") leaves Ray Client mode switched on in this
            # process: every later ray.init here, even "local", would then fail on an
            # AssertionError inside Ray. Shutting down switches it off.
            with contextlib.suppress(Exception):  # the init's error is the one to report
                ray.shutdown()
            why = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
            # The Ray Client server forks a server process for each client, and that child
            # sometimes dies at once: gRPC's poller in the forked, multi-threaded proxier
            # (ray-project/ray#63202, open; its stderr says "epoll_wait error: Bad file
            # descriptor"). A new connection gets a new process, so such a join is tried
            # again (benchmarks/ray_client_joins.py counts how often). The pause lets the
            # proxier finish with the dead one.
            if any(m in why for m in CLIENT_SERVER_DIED) and attempt < tries:
                attempt += 1
                time.sleep(1.0)
                continue
            if address == "local":
                raise ConnectionError(f"--ray local: Ray did not start here ({why})") from exc
            raise ConnectionError(
                f"--ray {address}: cannot join a Ray cluster there ({why}); start one (ray "
                "start --head), check the address and that its Ray version is this one's, or "
                "use --ray local"
            ) from exc


def _init(ray: Any, address: str, workers: int) -> None:
    if address == "local":
        ray.init(
            address="local",
            num_cpus=workers,
            include_dashboard=False,
            log_to_driver=False,
            # Ray starts its workers at niceness 15: beside any other busy process on this
            # machine they would get next to no CPU (an import took 20 times as long here).
            # A local run is the job at hand, as the process pool is.
            _system_config={"worker_niceness": 0},
        )
    else:
        ray.init(address=address, log_to_driver=False)


def check_address(address: str, timeout: float = 5.0) -> None:
    """A ConnectionError at once when nothing listens at ``address`` (``HOST:PORT`` or
    ``ray://HOST:PORT``): Ray itself would wait minutes for a cluster that is not there.
    ``local`` and ``auto`` pass (Ray finds those itself)."""
    if address in ("local", "auto"):
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ConnectionError(
            f"--ray {address}: not an address; give local, auto, HOST:PORT (a cluster's GCS, "
            "as ray start --head prints it) or ray://HOST:PORT (Ray Client)"
        )
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ConnectionError(
            f"--ray {address}: nothing answers there ({exc.strerror or exc}); start the "
            "cluster (ray start --head), check the address, or use --ray local"
        ) from None


@contextlib.contextmanager
def cluster_here(
    cpus: int, env: dict[str, str] | None = None, timeout: float | None = None
) -> Iterator[tuple[str, str]]:
    """A Ray cluster on 127.0.0.1 with ``cpus`` CPUs, for tests and benchmarks: started with
    ``ray start --head`` (its processes with ``env``, if given; each ``ray`` command within
    ``timeout`` s), stopped with ``ray stop --force`` on leaving. Yields its GCS address
    ``HOST:PORT`` and its Ray Client address ``ray://HOST:PORT``. A RuntimeError, before
    anything starts, where no ``ray`` command is beside this Python or a Ray cluster already
    runs here (that ``ray stop`` would end it too)."""
    refused = cannot_start_here()
    if refused:
        raise RuntimeError(refused)
    ray_cli = Path(sys.executable).with_name("ray")
    with socket.socket() as s, socket.socket() as c:
        s.bind(("127.0.0.1", 0))
        c.bind(("127.0.0.1", 0))
        port, client = s.getsockname()[1], c.getsockname()[1]
    start = [
        str(ray_cli), "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}",
        f"--ray-client-server-port={client}", f"--num-cpus={cpus}",
        "--include-dashboard=false", "--disable-usage-stats",
    ]  # fmt: skip
    subprocess.run(start, check=True, capture_output=True, timeout=timeout, env=env)
    try:
        yield f"127.0.0.1:{port}", f"ray://127.0.0.1:{client}"
    finally:
        stop = [str(ray_cli), "stop", "--force"]
        subprocess.run(stop, capture_output=True, timeout=timeout, env=env)


def cannot_start_here() -> str:
    """Why :func:`cluster_here` would refuse to start, or "" where it can."""
    if not Path(sys.executable).with_name("ray").is_file():
        return f"no ray command beside {sys.executable}: pip install 'lim2n[ray]'"
    if Path(os.environ.get("TMPDIR", "/tmp"), "ray", "ray_current_cluster").is_file():
        return "a Ray cluster already runs on this machine; its ray stop would end it"
    return ""
