"""One rendered episode written as an animated GIF (or the last frame as PNG)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from PIL import Image

import lim2n  # noqa: F401  (registers the envs)
from lim2n.policies import GapFollower


def run_demo(
    out: Path,
    seed: int = 1,
    policy: str = "gap",
    config: str | None = None,
    max_steps: int = 400,
    frame_stride: int = 2,
) -> str:
    """Run one episode of ``lim2n/Nav-v0`` and write its frames to ``out``; return a summary."""
    if out.suffix.lower() not in (".gif", ".png"):
        raise ValueError(f"--out must end in .gif or .png, got {out}")
    cfg: dict[str, Any] | str = config or {"max_steps": max_steps}
    env = gym.make("lim2n/Nav-v0", config=cfg, render_mode="rgb_array")
    driver = GapFollower.for_env(env) if policy == "gap" else None
    obs, info = env.reset(seed=seed)
    frames = [env.render()]
    total, steps = 0.0, 0
    while True:
        action = driver(obs) if driver else env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        if steps % max(1, frame_stride) == 0 or terminated or truncated:
            frames.append(env.render())
        if terminated or truncated:
            break
    dt = float(env.unwrapped.config.dt)  # type: ignore[attr-defined]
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
