"""One run the page watches: the env, who drives it, and its stream of server-sent events."""

from __future__ import annotations

import json
import math
import threading
import time
import uuid
from collections.abc import Callable, Generator, Iterator
from typing import Any, Literal

import numpy as np

from lim2n.envs.nav_env import NavEnv
from lim2n.metrics import Policy, outcome, reason
from lim2n.ui.told import Told

Driver = Literal["policy", "manual"]


def sse(event: str, data: dict[str, Any]) -> str:
    """One server-sent event."""
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"


def _r(v: float, nd: int = 3) -> float:
    return round(float(v), nd)


class Episode:
    """One run the page watches: the env, the driver, and the stream of frames."""

    beam_stride = 2
    """Every n-th laser beam is streamed."""

    def __init__(
        self,
        env: NavEnv,
        told: Told,
        policy: Policy | None,
        seed: int,
        speed: float,
        driver: Driver = "policy",
    ) -> None:
        options = told.plan.reset_options()  # a plan that asks a question does not run
        self.id = uuid.uuid4().hex
        self.env = env
        self.told = told
        self.driver = driver
        self.speed = 1.0 if driver == "manual" else speed
        self.seed = seed
        self.command = np.array([-1.0, 0.0], dtype=np.float32)
        """Manual command in action units: [-1, 0] stands still."""
        self.stop_requested = False
        self.streaming = False
        """Someone has begun to watch (the stream was claimed)."""
        self.finished = False
        """The outcome was computed (or the stream ended early)."""
        self.left = False
        """The watcher went away before the end; the episode will not go on."""
        self.created = time.monotonic()
        self._lock = threading.Lock()
        self.obs, info = env.reset(seed=seed, options=options)
        self.policy = policy
        self.trail: list[list[float]] = [list(info["pose"][:2])]
        self._sent = 0
        self.path_m = 0.0

    def control(self, linear: float, angular: float) -> None:
        """Manual driving: ``linear`` in [0, 1] of v_max, ``angular`` in [-1, 1] of w_max."""
        self.command = np.array([2.0 * linear - 1.0, angular], dtype=np.float32)

    def _frame(self) -> dict[str, Any]:
        u = self.env
        x, y, th = u.robot.pose
        crowd = u.crowd
        peds = [
            [_r(p[0], 2), _r(p[1], 2), _r(crowd.radii[i], 2), crowd.names[i] or str(crowd.ids[i])]
            for i, p in enumerate(crowd.positions)
        ]
        trail = self.trail[self._sent :]
        self._sent = len(self.trail)
        return {
            "step": int(u.steps),
            "t": _r(u.steps * u.config.dt, 2),
            "robot": [_r(x), _r(y), _r(th)],
            "target": [_r(v) for v in u.target],
            "peds": peds,
            "scan": [_r(r, 2) for r in u.scan[:: self.beam_stride]],
            "trail": [[_r(a), _r(b)] for a, b in trail],
        }

    def start_event(self) -> dict[str, Any]:
        """The ``start`` event: what stays the same for the whole run."""
        u = self.env
        return {
            "run_id": self.id,
            "dt": float(u.config.dt),
            "radius": float(u.robot.radius),
            "angles": [_r(a, 4) for a in u.lidar.angles[:: self.beam_stride]],
            "range_max": float(u.lidar.config.range_max),
            "goal": [_r(v) for v in u.goal],
            "driver": self.driver,
        }

    def _outcome(self, info: dict[str, Any], truncated: bool) -> dict[str, Any]:
        u = self.env
        flags = outcome(info, truncated)
        return {
            **{
                k: flags[k]
                for k in ("success", "completed", "collision", "alpha", "beta", "gamma", "timeout")
            },
            "stopped": self.stop_requested,
            "time_s": _r(u.steps * u.config.dt, 2),
            "path_m": _r(self.path_m, 2),
            "steps": int(u.steps),
            "reason": reason(flags, self.stop_requested),
            "truth": [c.to_dict() for c in u.hazards],
            "checkpoints": [list(cp.xy) for cp in u.checkpoints],
        }

    @property
    def over(self) -> bool:
        """Finished, or left by its watcher: its place may be taken."""
        return self.finished or self.left

    def claim(self) -> bool:
        """Begin watching; False when it is already watched or over."""
        with self._lock:
            if self.streaming or self.over:
                return False
            self.streaming = True
            return True

    def leave(self) -> None:
        """The watcher went away (or the run was dropped): a run not yet finished stops."""
        if not self.finished:
            self.stop_requested = True
            self.left = True

    def paced(self) -> Generator[tuple[str, float], None, None]:
        """Run the claimed episode: its server-sent events (``start``, ``frame``s,
        ``outcome``), each with the seconds to wait after sending it.

        ``speed`` times real time (0: as fast as it computes); at higher speeds only every
        few steps is sent, so the page gets at most about 20 frames a second.
        """
        dt = float(self.env.config.dt)
        stride = 5 if self.speed == 0 else max(1, math.ceil(self.speed / 2))
        try:
            yield sse("start", self.start_event()), 0.0
            yield sse("frame", self._frame()), 0.0
            info: dict[str, Any] = {}
            truncated = False
            while True:
                tick = time.monotonic()
                for _ in range(stride):
                    if self.driver == "manual" or self.policy is None:
                        action = self.command.copy()
                    else:
                        action = self.policy(self.obs)
                    self.obs, _, terminated, truncated, info = self.env.step(action)
                    self.trail.append(list(info["pose"][:2]))
                    self.path_m = float(info["path_length"])
                    if terminated or truncated or self.stop_requested:
                        break
                over = terminated or truncated or self.stop_requested
                wait = 0.0
                if not over and self.speed > 0:
                    wait = max(0.0, dt * stride / self.speed - (time.monotonic() - tick))
                yield sse("frame", self._frame()), wait
                if over:
                    break
            yield sse("outcome", self._outcome(info, truncated)), 0.0
        finally:
            self.finished = True

    def events(self, sleep: Callable[[float], None] = time.sleep) -> Iterator[str]:
        """Claim and run the episode, yielding its server-sent events and sleeping between
        frames (:meth:`paced`)."""
        if not self.claim():
            yield sse("error", {"error": "this run is already being watched or is over"})
            return
        for event, wait in self.paced():
            yield event
            if wait > 0:
                sleep(wait)
