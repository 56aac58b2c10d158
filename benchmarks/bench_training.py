"""SAC training throughput on lim2n/Nav-v0 for several settings, side by side in one run.

Run: ``python benchmarks/bench_training.py [--steps 1500]``. For each setting it trains
SAC ([256, 256], batch 256, the configs/sac.yaml env) for ``--steps`` env steps after a
short warm-up and prints env steps/s and gradient updates/s. ``algo`` is SB3's SAC (torch)
or SBX's (``pip install sbx-rl``: the same algorithm and API in JAX; skipped when it is not
installed). JAX is held to one CPU thread, as torch is with ``threads: 1``; with
``--jax-all-cores`` only the SBX rows run, JAX free to use every core.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import torch

from lim2n.policies.sac import TrainConfig, make_vec_env
from lim2n.policies.sb3 import import_sbx

SETTINGS: list[dict[str, Any]] = [
    {"algo": "sbx", "n_envs": 1, "vec_env": "dummy", "threads": 1, "train_freq": 1},
    {"algo": "sbx", "n_envs": 2, "vec_env": "dummy", "threads": 1, "train_freq": 1},
    {"n_envs": 1, "vec_env": "dummy", "threads": 1, "train_freq": 1},
    {"n_envs": 2, "vec_env": "dummy", "threads": 1, "train_freq": 1},
    {"n_envs": 2, "vec_env": "subproc", "threads": 1, "train_freq": 1},
    {"n_envs": 2, "vec_env": "dummy", "threads": 2, "train_freq": 1},
    {"n_envs": 2, "vec_env": "dummy", "threads": 1, "train_freq": 2},
]


def measure(
    setting: dict[str, Any], steps: int, jax_all_cores: bool = False
) -> tuple[float, float] | None:
    """(env steps/s, gradient updates/s) of one setting; None when its library is missing."""
    if setting.get("algo", "sb3") == "sbx":
        try:
            if jax_all_cores:
                import sbx  # JAX's own thread pool: every core the process may use

                SAC = sbx.SAC
            else:
                # One XLA CPU thread, the like of torch.set_num_threads(1).
                SAC = import_sbx().SAC
        except ImportError:
            return None
    else:
        from stable_baselines3 import SAC

    torch.set_num_threads(setting["threads"])
    cfg = TrainConfig.load(
        "configs/sac.yaml", {"n_envs": setting["n_envs"], "vec_env": setting["vec_env"]}
    )
    env = make_vec_env(cfg)
    warm = 512
    model = SAC(
        "MultiInputPolicy",
        env,
        batch_size=256,
        learning_starts=warm,
        train_freq=setting["train_freq"],
        gradient_steps=1,
        policy_kwargs={"net_arch": [256, 256]},
        seed=0,
    )
    model.learn(warm + 256)  # fill the buffer, compile numba, warm up torch
    n0, t0 = model._n_updates, time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    dt = time.perf_counter() - t0
    env.close()
    return steps / dt, (model._n_updates - n0) / dt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument(
        "--jax-all-cores",
        action="store_true",
        help="only the SBX rows, with JAX free to use every core (not held to one thread)",
    )
    args = parser.parse_args()
    head = ("algo", "n_envs", "vec_env", "threads", "train_freq", "env steps/s", "updates/s")
    print("  ".join(f"{h:>11}" for h in head))
    for s in SETTINGS:
        if args.jax_all_cores and s.get("algo") != "sbx":
            continue
        threads = "all" if args.jax_all_cores else s["threads"]
        row = (s.get("algo", "sb3"), s["n_envs"], s["vec_env"], threads, s["train_freq"])
        got = measure(s, args.steps, args.jax_all_cores)
        if got is None:
            print("  ".join(f"{v!s:>11}" for v in row) + "  (pip install sbx-rl)")
            continue
        sps, ups = got
        print("  ".join(f"{v!s:>11}" for v in row) + f"  {sps:11.1f}  {ups:11.1f}")


if __name__ == "__main__":
    main()
