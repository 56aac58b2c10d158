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
from lim2n.policies.sac import TrainConfig, read_meta, train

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
            "or leave those seeds out (seeds.json then sums up every seed there)"
        )
    if cfg.init_from:
        raise ConfigError("--seeds: init_from is not supported with --seeds yet; train each seed")
    return out


def train_seeds(
    cfg: TrainConfig, seeds: list[int], name: str, ray: str = "", progress_bar: bool = False
) -> dict[str, Any]:
    """Train ``cfg`` once per seed (locally one after another, or as Ray tasks on ``ray``:
    ``local``, ``auto``, ``HOST:PORT``, ``ray://HOST:PORT``); returns the summary written to
    ``out_dir/name/seeds.json`` (:func:`summarise`), every seed folder there included.

    Locally, a run stopped by Ctrl-C (saved, as ``train`` saves it) ends the loop: the seeds
    after it do not start, and the summary says ``stopped``. On Ray a seed that fails is
    named in the summary (``failed``); the others go on."""
    configs = seed_configs(cfg, seeds, name)
    parent = Path(cfg.out_dir) / name
    if ray and ray != "local" and _map_file(cfg):
        raise ConfigError(
            "--seeds --ray: env.world.map is a file on this machine, which a cluster's "
            "workers cannot read; use --ray local, a built-in map, or train without --ray"
        )
    parent.mkdir(parents=True, exist_ok=True)
    failed: dict[str, str] = {}
    if ray:
        failed = _train_on_ray(configs, ray, parent)
    else:
        for c in configs:
            run = train(c, progress_bar=progress_bar)
            if read_meta(run).get("stopped_by"):
                break
    summary = summarise(parent)
    for k, why in failed.items():
        summary["seeds"][k] = {"evaluations": 0, "failed": why}
    (parent / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _map_file(cfg: TrainConfig) -> bool:
    """Whether the run's map is a file of this machine's (not a built-in name)."""
    ref = cfg.env.world.map
    return isinstance(ref, str) and ("/" in ref or ref.endswith((".yaml", ".yml")))


def summarise(parent: Path) -> dict[str, Any]:
    """Each seed folder's (``seed-<k>``) held-out success (its ``eval.csv``: the last and the
    best evaluation, with their steps; ``stopped`` when its run was stopped before its end)
    and, over the seeds that have an evaluation, their mean and sd."""
    runs: dict[str, Any] = {}
    folders = sorted(parent.glob("seed-*"), key=lambda f: (len(f.name), f.name))
    for folder in folders:
        k = folder.name.removeprefix("seed-")
        stopped = (
            bool(read_meta(folder).get("stopped_by")) if (folder / "meta.json").is_file() else False
        )
        path = folder / "eval.csv"
        try:
            with path.open(newline="") as fh:
                rows = [r for r in csv.DictReader(fh) if _complete(r)]
        except OSError:
            rows = []
        if not rows:
            runs[k] = {"evaluations": 0, "stopped": stopped}
            continue
        best = max(rows, key=lambda r: (float(r["success_rate"]), -float(r["collision"])))
        runs[k] = {
            "evaluations": len(rows),
            "last_success": float(rows[-1]["success_rate"]),
            "last_steps": int(rows[-1]["timesteps"]),
            "best_success": float(best["success_rate"]),
            "best_steps": int(best["timesteps"]),
            "stopped": stopped,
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


def _complete(row: dict[str, Any]) -> bool:
    """Whether an ``eval.csv`` row has its numbers (not a line cut short)."""
    try:
        float(row["success_rate"]), float(row["collision"]), int(row["timesteps"])
    except (KeyError, TypeError, ValueError):
        return False
    return True


def _pack(folder: Path) -> bytes:
    """``folder`` as a gzipped tar, without replay buffers."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        tar.add(folder, arcname=".", filter=lambda m: None if "replay_buffer" in m.name else m)
    return buf.getvalue()


def _unpack(data: bytes, folder: Path) -> None:
    folder.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        for member in tar.getmembers():  # what _pack wrote: plain files and folders inside
            inside = not Path(member.name).is_absolute() and ".." not in Path(member.name).parts
            if not inside or not (member.isfile() or member.isdir()):
                raise ValueError(f"a seed's packed run holds {member.name!r}; refused")
        tar.extractall(folder)  # every member checked above


def train_task(config: dict[str, Any]) -> bytes:
    """A Ray task's work: the run ``config`` (a TrainConfig as a dict) trained in this
    worker's temporary folder, returned packed (:func:`_pack`)."""
    cfg = from_dict(TrainConfig, config)
    with tempfile.TemporaryDirectory(prefix="lim2n-seed-") as tmp:
        run = train(replace(cfg, out_dir=tmp), progress_bar=False)
        return _pack(run)


def _train_on_ray(configs: list[TrainConfig], address: str, parent: Path) -> dict[str, str]:
    """Each of ``configs`` as a Ray task on ``address``; their run folders into ``parent``
    as each returns. Returns the seeds that failed, with why (the others go on)."""
    from lim2n.cluster import connect

    ray, started = connect(address, workers=os.cpu_count() or 1)
    pending: dict[Any, TrainConfig] = {}
    failed: dict[str, str] = {}
    try:
        largest = max((n["Resources"].get("CPU", 0) for n in ray.nodes() if n["Alive"]), default=0)
        # A GPU each where the cluster has one for every seed; else they all train on CPUs
        # (SAC's small networks gain little from a GPU; a shared one would queue them).
        gpus = 1 if ray.cluster_resources().get("GPU", 0) >= len(configs) else 0
        for c in configs:
            cpus = c.n_envs if c.vec_env == "subproc" else c.torch_threads
            if cpus > largest:
                raise ConfigError(
                    f"--seeds --ray: a run asks for {cpus} CPUs (n_envs with vec_env: subproc, "
                    f"else torch_threads) and the largest node has {largest:g}; lower it"
                )
            task = ray.remote(num_cpus=cpus, num_gpus=gpus, max_retries=1)(train_task)
            pending[task.remote(to_dict(c))] = c
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            c = pending.pop(done[0])
            folder = parent / c.run_name
            try:
                packed = ray.get(done[0])
            except ray.exceptions.RayError as exc:
                failed[str(c.seed)] = " ".join(str(exc).split())[:300]
                continue
            _unpack(packed, folder)
            # Its config names where it trained (a worker's temporary folder): name this one.
            saved = yaml.safe_load((folder / "config.yaml").read_text())
            saved.update(out_dir=str(parent), run_name=c.run_name)
            (folder / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    finally:
        for ref in pending:  # a stop (Ctrl-C): the seeds still training are given up
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
    return failed
