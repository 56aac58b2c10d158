"""One deterministic SAC action: SB3's ``model.predict`` against lim2n's ``deterministic``.

``lim2n.policies.sb3.deterministic`` gives the same actions as ``predict(obs,
deterministic=True)`` (checked here on every timed observation) without switching every
layer to eval mode on each call. Times both on the same observations from the shipped
model's own env, one torch thread, interleaved in rounds so that machine noise hits both.
Run: ``python benchmarks/bench_policy_act.py [--calls 2000] [--model models/sac_lim2n.zip]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000, help="timed calls of each")
    parser.add_argument("--model", default="models/sac_lim2n.zip")
    args = parser.parse_args()

    import gymnasium as gym
    import torch

    import lim2n  # noqa: F401  (registers the envs)
    from lim2n.policies.registry import PolicyRef
    from lim2n.policies.sb3 import deterministic, load_sac

    torch.set_num_threads(1)
    model = load_sac(args.model, device="cpu")
    env = gym.make("lim2n/Nav-v0", config=PolicyRef(args.model).env_config())
    act = deterministic(model)
    obs, _ = env.reset(seed=0)
    observations = []
    for _ in range(200):
        observations.append(obs)
        obs, _, terminated, truncated, _ = env.step(act(obs))
        if terminated or truncated:
            obs, _ = env.reset()
    same = sum(
        np.array_equal(model.predict(o, deterministic=True)[0], act(o)) for o in observations
    )
    times = {"predict": [], "deterministic": []}
    rounds = max(1, args.calls // len(observations))
    for _ in range(rounds):
        t = time.perf_counter()
        for o in observations:
            model.predict(o, deterministic=True)
        times["predict"].append((time.perf_counter() - t) / len(observations))
        t = time.perf_counter()
        for o in observations:
            act(o)
        times["deterministic"].append((time.perf_counter() - t) / len(observations))
    print(f"identical actions: {same}/{len(observations)}")
    med = {k: float(np.median(v)) * 1000 for k, v in times.items()}
    for k, v in med.items():
        print(f"{k:14s} median {v:.3f} ms per action ({rounds} rounds of {len(observations)})")
    print(f"ratio predict / deterministic: {med['predict'] / med['deterministic']:.2f}x")


if __name__ == "__main__":
    main()
