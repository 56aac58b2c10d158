"""One rendered episode written as an animated GIF (or the last frame as PNG)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from PIL import Image

import lim2n  # noqa: F401  (registers the envs)
from lim2n.envs.config import EnvConfig
from lim2n.policies.registry import PolicyRef


def run_demo(
    out: Path,
    seed: int = 1,
    policy: str = "gap",
    config: str | None = None,
    max_steps: int = 400,
    frame_stride: int = 2,
) -> str:
    """Run one episode of ``lim2n/Nav-v0`` driven by ``policy`` (a registry name or an SB3
    SAC ``.zip``, in the env of its run folder) and write its frames to ``out``; return a
    summary."""
    if out.suffix.lower() not in (".gif", ".png"):
        raise ValueError(f"--out must end in .gif or .png, got {out}")
    ref = PolicyRef(policy)
    trained = ref.env_config()
    cfg: EnvConfig | dict[str, Any] | str = config or (
        {"max_steps": max_steps} if trained is None else replace(trained, max_steps=max_steps)
    )
    env = gym.make("lim2n/Nav-v0", config=cfg, render_mode="rgb_array")
    act = ref.make(env)
    obs, info = env.reset(seed=seed)
    frames = [env.render()]
    total, steps = 0.0, 0
    while True:
        action = act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        if steps % max(1, frame_stride) == 0 or terminated or truncated:
            frames.append(env.render())
        if terminated or truncated:
            break
    dt = float(env.get_wrapper_attr("config").dt)
    env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(np.asarray(f)) for f in frames if f is not None]
    if out.suffix.lower() == ".gif":
        dt_ms = round(1000 * dt * max(1, frame_stride))
        images[0].save(out, save_all=True, append_images=images[1:], duration=dt_ms, loop=0)
    else:
        images[-1].save(out)
    outcome = "success" if info["is_success"] else "collision" if info["collision"] else "timeout"
    return (
        f"wrote {out} ({len(images)} frames): {outcome} after {steps} steps "
        f"({steps * dt:.1f} s), return {total:.2f}"
    )
