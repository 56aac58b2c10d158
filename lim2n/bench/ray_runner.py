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

import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from lim2n.bench.journal import file_digest
from lim2n.cluster import RemoteError, connect
from lim2n.policies.sac import run_config_path

BATCH = 4
"""Episodes per Ray task: few enough to spread a small sweep, enough to amortise a task."""
MAX_RETRIES = 3
"""Times Ray reruns a task whose worker process or node died."""


def model_blob(model: str) -> dict[str, Any]:
    """The model zip and its run config (``config.yaml`` beside it, or one folder up for a
    checkpoint: the env the policy needs), as bytes for the object store, with the zip's
    digest. On the worker the config lands beside the model."""
    path = Path(model)
    config = run_config_path(path)
    return {
        "name": path.name,
        "sha256": file_digest(path),
        "zip": path.read_bytes(),
        "config": None if config is None else config.read_bytes(),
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
    jobs: list[dict[str, Any]],
    blob: dict[str, Any] | None,
    episode: Callable[[dict[str, Any]], dict[str, Any]],
    fail_once: str = "",
) -> list[dict[str, Any]]:
    """A Ray task's work: ``episode`` of each of ``jobs`` (the runner's one-episode
    function), with the model of ``blob`` (None: no method here needs one). ``fail_once``
    (tests only) is a marker path: the first worker to find it missing creates it and dies,
    as a lost worker would, so Ray's retry runs."""
    if fail_once and not os.path.exists(fail_once):
        Path(fail_once).touch()
        os._exit(1)
    model = _materialise(blob) if blob is not None else None
    return [episode({**job, "model": model} if model else job) for job in jobs]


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
    episode: Callable[[dict[str, Any]], dict[str, Any]],
    fail_once: str = "",
) -> None:
    """Run ``episode`` (an importable function: Ray sends it by name) of each job of
    ``todo`` as Ray tasks on ``address`` (:func:`lim2n.cluster.connect`), calling
    ``on_result`` with each finished episode as its task returns. ``model``: the SAC model
    file the jobs' methods need (None: none does)."""
    ray, started = connect(address, workers)
    pending: list[Any] = []
    try:
        blob = ray.put(model_blob(model)) if model else None
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(run_batch)
        pending = [task.remote(batch, blob, episode, fail_once) for batch in batches(todo)]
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
