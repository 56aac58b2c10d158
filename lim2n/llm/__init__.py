"""Language layer: instructions (text or voice) to validated plans over a semantic map.

``parse_instruction(text, map, backend)`` returns the plan JSON of DESIGN.md (the shape
``lim2n parse`` prints); ``transcribe(wav_path, map)`` turns a recording into text. The
offline ``rules`` backend needs nothing beyond the base install; the ``openai`` backend
needs the ``llm`` extra and voice the ``asr`` extra, both imported only when used.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from lim2n.llm.functions import FunctionError, FunctionLibrary
from lim2n.llm.interpreter import ConstraintSpec, InstructionError, PlanSpec, interpret
from lim2n.llm.semantic_map import SemanticMap

if TYPE_CHECKING:
    from lim2n.envs.static_map import StaticMap

BACKENDS = ("rules", "openai")
MAX_INSTRUCTION_CHARS = 10_000
"""Longest instruction, in characters (a spoken one is a few hundred); a longer one is
refused before any parsing, so no text can keep a parser busy for long."""

_LIBRARIES: dict[int, tuple[SemanticMap, FunctionLibrary]] = {}


def function_library(smap: SemanticMap) -> FunctionLibrary:
    """The (cached) function library of a semantic map, so free-side points are computed once."""
    key = id(smap)
    cached = _LIBRARIES.get(key)
    if cached is None or cached[0] is not smap:
        if len(_LIBRARIES) > 32:
            _LIBRARIES.clear()
        cached = (smap, FunctionLibrary(smap))
        _LIBRARIES[key] = cached
    return cached[1]


def parse_instruction(
    text: str,
    map: StaticMap | SemanticMap | str | Path = "apartment",
    backend: str = "rules",
    **backend_options: Any,
) -> dict[str, Any]:
    """The DESIGN.md plan for an instruction; ``clarify`` is set when it needs an answer.

    ``map`` is a built-in map name, a map YAML path (a Nav2 map YAML too) or a loaded map;
    its objects and regions (rooms) are the places a plan may name; ``backend`` is
    ``"rules"`` (offline, the default) or ``"openai"`` (any OpenAI-compatible server; see
    :class:`lim2n.llm.openai_backend.OpenAIConfig` for ``backend_options``).
    """
    if not isinstance(text, str):
        raise TypeError(f"instruction must be a string, got {type(text).__name__}")
    if not text.strip():
        raise InstructionError("empty instruction: say where to go, whom to follow or guide")
    if len(text) > MAX_INSTRUCTION_CHARS:
        raise InstructionError(
            f"the instruction has {len(text):,} characters, more than the "
            f"{MAX_INSTRUCTION_CHARS:,} one may have; say it in fewer words"
        )
    smap = SemanticMap.load(map)
    lib = function_library(smap)
    spec: PlanSpec
    if backend == "rules":
        if backend_options:
            raise InstructionError(
                f"the rules backend takes no options, got {', '.join(sorted(backend_options))}"
            )
        from lim2n.llm.rules import RulesBackend

        spec = RulesBackend(smap).parse(text)
    elif backend == "openai":
        from lim2n.llm.openai_backend import OpenAIBackend

        spec = OpenAIBackend(smap, **backend_options).parse(text)
    else:
        raise InstructionError(
            f"unknown backend {_short(backend)}; choose one of {', '.join(BACKENDS)}"
        )
    return interpret(spec, lib)


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def transcribe(
    wav_path: str | Path, map: StaticMap | SemanticMap | str | Path = "apartment", **options: Any
) -> str:
    """Speech to text for a WAV file (offline pocketsphinx, grammar from the map's names)."""
    from lim2n.llm.asr import transcribe as _transcribe

    return _transcribe(wav_path, SemanticMap.load(map), **options)


__all__ = [
    "BACKENDS",
    "MAX_INSTRUCTION_CHARS",
    "ConstraintSpec",
    "FunctionError",
    "FunctionLibrary",
    "InstructionError",
    "PlanSpec",
    "SemanticMap",
    "function_library",
    "interpret",
    "parse_instruction",
    "transcribe",
]
