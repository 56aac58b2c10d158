"""The benchmark's episodes as Ray tasks, on a local Ray runtime or a cluster (``--ray``).

Ray (``pip install 'lim2n[ray]'``) is imported here only, on first use. Episodes go out in
small batches, one task each (one CPU); a task whose worker dies is retried by Ray
(``max_retries``). The model file and its run config travel through Ray's object store, not
a shared disk: each worker writes them once into its temporary folder, named by the model's
digest. The nodes need lim2n (with the same version) installed; nothing else of this machine.
Results are the same episodes, seed for seed, as the local pool's: every episode is seeded
from its job, whoever runs it.
"""

from __future__ import annotations

import importlib
import os
import socket
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from lim2n.bench.journal import file_digest

BATCH = 4
"""Episodes per Ray task: few enough to spread a small sweep, enough to amortise a task."""
MAX_RETRIES = 3
"""Times Ray reruns a task whose worker process or node died."""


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
    if address not in ("local", "auto"):
        _reachable(address)
    try:
        if address == "local":
            ray.init(
                address="local",
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                # Ray starts its workers at niceness 15: beside any other busy process on
                # this machine they would get next to no CPU (an import took 20 times as
                # long here). A local run is the job at hand, as the process pool is.
                _system_config={"worker_niceness": 0},
            )
        else:
            ray.init(address=address, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        why = " ".join(str(exc).split())
        if address == "local":
            raise ConnectionError(f"--ray local: Ray did not start here ({why})") from None
        raise ConnectionError(
            f"--ray {address}: cannot join a Ray cluster there ({why}); start one (ray start "
            "--head), check the address and that its Ray version is this one's, or use --ray "
            "local"
        ) from None
    return ray, True


def _reachable(address: str, timeout: float = 5.0) -> None:
    """A ConnectionError at once when nothing listens at ``address`` (``HOST:PORT`` or
    ``ray://HOST:PORT``): Ray itself would wait minutes for a cluster that is not there."""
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


def model_blob(model: str) -> dict[str, Any]:
    """The model zip and its run config (``config.yaml`` beside it, or one folder up for a
    checkpoint: the env the policy needs), as bytes for the object store, with the zip's
    digest. On the worker the config lands beside the model."""
    path = Path(model)
    # Where run_env_config looks: beside the model, or one folder up (a checkpoint's).
    found = [f / "config.yaml" for f in (path.parent, path.parent.parent)]
    config = next((c for c in found if c.is_file()), path.parent / "config.yaml")
    return {
        "name": path.name,
        "sha256": file_digest(path),
        "zip": path.read_bytes(),
        "config": config.read_bytes() if config.is_file() else None,
    }


def _materialise(blob: dict[str, Any]) -> str:
    """The path, on this worker, of the model in ``blob``: written once per digest."""
    folder = Path(tempfile.gettempdir()) / "lim2n-ray-models" / blob["sha256"]
    path = folder / blob["name"]
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        if blob["config"] is not None:
            _write_once(folder / "config.yaml", blob["config"])
        _write_once(path, blob["zip"])  # last: its presence says the folder is complete
    return str(path)


def _write_once(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary name (two workers may race)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def run_batch(
    jobs: list[dict[str, Any]], blob: dict[str, Any] | None, fail_once: str = ""
) -> list[dict[str, Any]]:
    """A Ray task's work: the episodes of ``jobs``, with the model of ``blob`` (None: no
    method here needs one). ``fail_once`` (tests only) is a marker path: the first worker
    to find it missing creates it and dies, as a lost worker would, so Ray's retry runs."""
    if fail_once and not os.path.exists(fail_once):
        Path(fail_once).touch()
        os._exit(1)
    from lim2n.bench.runner import _run

    model = _materialise(blob) if blob is not None else None
    return [_run({**job, "model": model} if model else job) for job in jobs]


def batches(todo: list[dict[str, Any]], size: int = BATCH) -> Iterator[list[dict[str, Any]]]:
    """``todo`` in runs of ``size``, in order (a batch is mostly one test's episodes, so a
    worker keeps its env from one episode to the next)."""
    for i in range(0, len(todo), size):
        yield todo[i : i + size]


def run_on_ray(
    todo: list[dict[str, Any]],
    address: str,
    workers: int,
    model: str | None,
    on_result: Callable[[dict[str, Any]], None],
    fail_once: str = "",
) -> None:
    """Run the jobs ``todo`` as Ray tasks on ``address`` (:func:`connect`), calling
    ``on_result`` with each finished episode as its task returns. ``model``: the SAC model
    file the jobs' methods need (None: none does)."""
    ray, started = connect(address, workers)
    pending: list[Any] = []
    try:
        blob = ray.put(model_blob(model)) if model else None
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(run_batch)
        pending = [task.remote(batch, blob, fail_once) for batch in batches(todo)]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                finished = ray.get(done[0])
            except ray.exceptions.RayError as exc:
                raise RemoteError(" ".join(str(exc).split())[:500]) from None
            for result in finished:
                on_result(result)
    finally:
        for ref in pending:  # a stop: what is still running is not wanted any more
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
