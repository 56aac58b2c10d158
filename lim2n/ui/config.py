"""The browser UI server's settings, and the error for an optional part it cannot offer."""

from __future__ import annotations

import re
import typing
from dataclasses import dataclass, field, fields

from lim2n.config import ConfigError, num, validate
from lim2n.sketch.strokes import SketchConfig


class Unavailable(RuntimeError):
    """An optional part (the language layer, speech-to-text) is not installed."""


HOST_NAME = re.compile(r"^(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,251}[A-Za-z0-9])?)$")
"""A host name or IPv4 address, or an IPv6 address in brackets, as a Host header writes it."""


def host_entry(entry: str) -> tuple[str, int | None]:
    """``name`` or ``name:port`` (IPv6 in brackets) as a lower-case name and its port (None:
    any port the server is bound to); ValueError says what is wrong."""
    name, port = entry.strip().lower(), None
    head, sep, tail = name.rpartition(":")
    if sep and not tail.startswith(":") and not head.endswith(":") and "]" not in tail:
        if not (tail.isdigit() and 0 < int(tail) < 65536):
            raise ValueError(f"{entry!r}: the port after ':' must be 1..65535")
        name, port = head, int(tail)
    if not HOST_NAME.match(name):
        raise ValueError(
            f"{entry!r} is not a host name, an IPv4 address or an [IPv6] address "
            "(optionally with :port)"
        )
    return name, port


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
    people_monitor: bool = True
    """Run the people monitor (:mod:`lim2n.envs.shield`) between the policy and the robot,
    whatever the policy's run config says (off: the run config decides). On by default: on
    Benchmark v2 it cuts the shipped policy's collisions with people from 18% to 3%
    (Pedestrian)."""
    pixels_per_metre: int = num(60, ge=10, le=200, unit="px/m")
    """Scale of the map picture."""
    max_picture_side: int = num(4000, ge=200, le=16000, unit="px")
    """Longest side of the map picture: a large map is drawn at a smaller scale than
    ``pixels_per_metre`` so that it stays this size."""
    max_body_bytes: int = num(256 * 1024, ge=1024, le=64 * 1024 * 1024, unit="bytes")
    """Largest JSON request body."""
    max_audio_bytes: int = num(2 * 1024 * 1024, ge=1024, le=256 * 1024 * 1024, unit="bytes")
    """Largest voice upload (about 60 s of 16 kHz 16-bit mono WAV)."""
    max_audio_seconds: float = num(30.0, gt=0.0, le=600.0, unit="s")
    """Longest voice recording."""
    max_runs: int = num(4, ge=1, le=64)
    """Episodes kept at once. A new run takes the place of a finished one (the oldest
    first); while every place holds a run still going, a new run is refused (429)."""
    claim_seconds: float = num(30.0, gt=0.0, le=3600.0, unit="s")
    """A started run that nobody has begun to watch for this long is given up, so that its
    place can be taken."""
    max_workers: int = num(2, ge=1, le=32)
    """Slow requests (reading a sketch, parsing, speech-to-text, starting a run) worked on
    at once; one more is refused (429) instead of waiting behind them."""
    work_seconds: float = num(20.0, gt=0.0, le=600.0, unit="s")
    """Longest a sketch reading or a plan may take before the request is answered 504."""
    transcribe_seconds: float = num(120.0, gt=0.0, le=3600.0, unit="s")
    """Longest speech-to-text of one recording (504 after)."""
    start_seconds: float = num(60.0, gt=0.0, le=600.0, unit="s")
    """Longest the start of a run (the env, its reset and the policy) may take (504 after)."""
    allowed_hosts: tuple[str, ...] = ()
    """Names the page may be opened by besides ``localhost``, ``127.0.0.1``, ``[::1]`` and
    the bound address: ``name`` or ``name:port`` (IPv6 in brackets). Requests whose Host or
    Origin header names anything else are refused (403), so that a web page elsewhere
    cannot drive the robot through DNS rebinding."""
    sketch: SketchConfig = field(default_factory=SketchConfig)

    def __post_init__(self) -> None:
        hints = typing.get_type_hints(type(self))
        for f in fields(self):
            value, hint = getattr(self, f.name), hints[f.name]
            if hint is int and (isinstance(value, bool) or not isinstance(value, int)):
                raise ConfigError(f"UIConfig.{f.name}: expected an integer, got {value!r}")
            if hint is float and (isinstance(value, bool) or not isinstance(value, int | float)):
                raise ConfigError(f"UIConfig.{f.name}: expected a number, got {value!r}")
            if hint is str and (not isinstance(value, str) or not value.strip()):
                raise ConfigError(f"UIConfig.{f.name}: expected a non-empty string, got {value!r}")
        if not isinstance(self.sketch, SketchConfig):
            raise ConfigError(f"UIConfig.sketch: expected a SketchConfig, got {self.sketch!r}")
        if not isinstance(self.allowed_hosts, tuple):
            raise ConfigError(
                f"UIConfig.allowed_hosts: expected a tuple of names, got {self.allowed_hosts!r}"
            )
        for i, entry in enumerate(self.allowed_hosts):
            if not isinstance(entry, str):
                raise ConfigError(f"UIConfig.allowed_hosts[{i}]: expected a string, got {entry!r}")
            try:
                host_entry(entry)
            except ValueError as exc:
                raise ConfigError(f"UIConfig.allowed_hosts[{i}]: {exc}") from None
        validate(self, "UIConfig")
