"""Several seeds of one training config: one after another here, or as Ray tasks.

``train.py --config C --seeds 0 1 2 [--ray ADDRESS]`` trains one run per seed in
``out_dir/<run-name>/seed-<k>/`` (each the usual run folder: config, TensorBoard,
checkpoints, ``model.zip``) and writes ``out_dir/<run-name>/seeds.json``, the seeds'
held-out success (their ``eval.csv``) with the mean and standard deviation.

On Ray each seed is one task that asks for the CPUs its run uses (``n_envs`` with
``vec_env: subproc``, else ``torch_threads``) and one GPU where the cluster has any. The run
trains in the worker's temporary folder and comes back as a packed folder through Ray's
object store, so no shared disk is needed; the replay buffers stay behind (about 0.5 GB
each), so a seed trained on Ray resumes only from a fresh run of its own.
"""

from __future__ import annotations

import csv
import io
import json
import os
import statistics
import tarfile
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml

from lim2n.config import ConfigError, from_dict, to_dict
from lim2n.policies.sac import TrainConfig, train

SUMMARY = "seeds.json"


def seed_configs(cfg: TrainConfig, seeds: list[int], name: str) -> list[TrainConfig]:
    """The run of each seed: ``cfg`` with that seed, in ``out_dir/name/seed-<k>``."""
    if not seeds:
        raise ConfigError("--seeds: name at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"--seeds: each seed once, got {seeds}")
    parent = Path(cfg.out_dir) / name
    out = [replace(cfg, seed=k, out_dir=str(parent), run_name=f"seed-{k}") for k in seeds]
    taken = [c.run_name for c in out if (parent / c.run_name).exists()]
    if taken:
        raise ConfigError(
            f"--seeds: {parent} already has {', '.join(taken)}; pick another --run-name, "
            "or leave those seeds out"
        )
    if cfg.init_from:
        raise ConfigError("--seeds: init_from is not supported with --seeds yet; train each seed")
    return out


def train_seeds(
    cfg: TrainConfig, seeds: list[int], name: str, ray: str = "", progress_bar: bool = False
) -> dict[str, Any]:
    """Train ``cfg`` once per seed (locally one after another, or as Ray tasks on ``ray``:
    ``local``, ``auto``, ``HOST:PORT``, ``ray://HOST:PORT``); returns the summary written to
    ``out_dir/name/seeds.json`` (:func:`summarise`)."""
    configs = seed_configs(cfg, seeds, name)
    parent = Path(cfg.out_dir) / name
    parent.mkdir(parents=True, exist_ok=True)
    if ray:
        _train_on_ray(configs, ray, parent)
    else:
        for c in configs:
            train(c, progress_bar=progress_bar)
    summary = summarise(parent, seeds)
    (parent / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def summarise(parent: Path, seeds: list[int]) -> dict[str, Any]:
    """Each seed's held-out success (its ``eval.csv``: the last and the best evaluation,
    with their steps) and, over the seeds that have one, their mean and sd."""
    runs: dict[str, Any] = {}
    for k in seeds:
        path = parent / f"seed-{k}" / "eval.csv"
        rows = list(csv.DictReader(path.open())) if path.is_file() else []
        if not rows:
            runs[str(k)] = {"evaluations": 0}
            continue
        best = max(rows, key=lambda r: (float(r["success_rate"]), -float(r["collision"])))
        runs[str(k)] = {
            "evaluations": len(rows),
            "last_success": float(rows[-1]["success_rate"]),
            "last_steps": int(rows[-1]["timesteps"]),
            "best_success": float(best["success_rate"]),
            "best_steps": int(best["timesteps"]),
        }
    out: dict[str, Any] = {"seeds": runs}
    for what in ("last_success", "best_success"):
        values = [r[what] for r in runs.values() if what in r]
        if values:
            out[what] = {
                "mean": statistics.fmean(values),
                "sd": statistics.stdev(values) if len(values) > 1 else 0.0,
                "n": len(values),
            }
    return out


def _pack(folder: Path) -> bytes:
    """``folder`` as a gzipped tar, without replay buffers."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        tar.add(folder, arcname=".", filter=lambda m: None if "replay_buffer" in m.name else m)
    return buf.getvalue()


def _unpack(data: bytes, folder: Path) -> None:
    folder.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        tar.extractall(folder, filter="data")


def train_task(config: dict[str, Any]) -> bytes:
    """A Ray task's work: the run ``config`` (a TrainConfig as a dict) trained in this
    worker's temporary folder, returned packed (:func:`_pack`)."""
    cfg = from_dict(TrainConfig, config)
    with tempfile.TemporaryDirectory(prefix="lim2n-seed-") as tmp:
        run = train(replace(cfg, out_dir=tmp), progress_bar=False)
        return _pack(run)


def _train_on_ray(configs: list[TrainConfig], address: str, parent: Path) -> None:
    """Each of ``configs`` as a Ray task on ``address``; their run folders into ``parent``
    as each returns."""
    from lim2n.bench.ray_runner import connect

    ray, started = connect(address, workers=os.cpu_count() or 1)
    pending: dict[Any, TrainConfig] = {}
    try:
        gpus = 1 if ray.cluster_resources().get("GPU", 0) >= 1 else 0
        for c in configs:
            cpus = c.n_envs if c.vec_env == "subproc" else c.torch_threads
            task = ray.remote(num_cpus=cpus, num_gpus=gpus, max_retries=1)(train_task)
            pending[task.remote(to_dict(c))] = c
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            c = pending.pop(done[0])
            folder = parent / c.run_name
            _unpack(ray.get(done[0]), folder)
            # Its config names where it trained (a worker's temporary folder): name this one.
            saved = yaml.safe_load((folder / "config.yaml").read_text())
            saved.update(out_dir=str(parent), run_name=c.run_name)
            (folder / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
