"""The package's shape: no import loops, and each layer imports only the layers below it.

Imports are read from the source (every ``import`` and ``from ... import``, at module level
or inside a function, but not under ``if TYPE_CHECKING:``), so a lazy import that would close
a loop at run time counts too. docs/architecture.md draws the same layers.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "lim2n"

# Rank of each part: a module may import its own part and any part of a lower rank.
LAYERS = {
    "lim2n": 1,
    "lim2n.config": 1,
    "lim2n.cluster": 1,
    "lim2n.errors": 0,
    "lim2n.envs": 2,
    "lim2n.metrics": 3,
    "lim2n.llm": 3,
    "lim2n.sketch": 3,
    "lim2n.plan": 4,
    "lim2n.policies": 4,
    "lim2n.bench": 5,
    "lim2n.ui": 5,
    "lim2n.hw": 5,
    "lim2n.demo": 5,
    "lim2n.cli": 6,
    "lim2n.__main__": 7,
}


def _name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _part(module: str) -> str:
    return ".".join(module.split(".")[:2])


def imports_of(module: str) -> set[str]:
    """The lim2n modules ``module`` imports at run time."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    typing_only = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for n in ast.walk(node)
    }
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "lim2n"}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] != "lim2n":
                continue
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                out.add(sub if sub in MODULES else node.module)
    # Importing a module runs its package's __init__ too; only the named module is an edge.
    return {m for m in out if m in MODULES and m != module}


GRAPH = {m: imports_of(m) for m in MODULES}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import loop in ``graph`` as a path ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return [*stack[stack.index(n) :], n]
            if n not in state and (loop := visit(n)) is not None:
                return loop
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (loop := visit(m)) is not None:
            return loop
    return None


def test_the_cycle_finder_finds_a_loop() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_no_import_loops() -> None:
    loop = find_cycle(GRAPH)
    assert loop is None, "import loop: " + " -> ".join(loop or [])


def test_every_module_has_a_layer() -> None:
    missing = sorted({_part(m) for m in MODULES} - set(LAYERS))
    assert not missing, f"add {missing} to LAYERS here and to docs/architecture.md"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_go_down_the_layers(module: str) -> None:
    rank = LAYERS[_part(module)]
    upward = sorted(
        m for m in GRAPH[module] if _part(m) != _part(module) and LAYERS[_part(m)] >= rank
    )
    assert not upward, f"{module} (layer {rank}) imports {upward} from its layer or above"
