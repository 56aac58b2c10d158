"""The browser UI server's settings, and the error for an optional part it cannot offer."""

from __future__ import annotations

from dataclasses import dataclass, field

from lim2n.sketch.strokes import SketchConfig


class Unavailable(RuntimeError):
    """An optional part (the language layer, speech-to-text) is not installed."""


@dataclass(frozen=True)
class UIConfig:
    """The browser UI server: what it serves, who drives, and the request limits."""

    map: str = "apartment"
    """Map of free runs: a built-in name, a map YAML or a Nav2 map YAML (the robot's own
    map); the built-in scenarios bring their own. Another map than the apartment opens
    first."""
    policy: str = "planner"
    """Who drives (:mod:`lim2n.policies.registry`): ``planner`` (A* with constraint info),
    ``gap``, ``random``, or an SB3 SAC ``.zip``."""
    backend: str = "rules"
    """``lim2n.llm`` parser backend."""
    pixels_per_metre: int = 60
    """Scale of the map picture."""
    max_body_bytes: int = 256 * 1024
    """Largest JSON request body."""
    max_audio_bytes: int = 2 * 1024 * 1024
    """Largest voice upload (about 60 s of 16 kHz 16-bit mono WAV)."""
    max_audio_seconds: float = 30.0
    """Longest voice recording."""
    max_runs: int = 4
    """Episodes kept at once; the oldest finished one is dropped for a new one."""
    sketch: SketchConfig = field(default_factory=SketchConfig)

    def __post_init__(self) -> None:
        if not 10 <= self.pixels_per_metre <= 200:
            raise ValueError("pixels_per_metre must be in [10, 200]")
        if self.max_body_bytes < 1024 or self.max_audio_bytes < 1024 or self.max_runs < 1:
            raise ValueError("UI limits must allow at least 1 KiB bodies and one run")
