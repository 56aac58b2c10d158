"""Sketch layer and browser UI: strokes on the map to constraints, and ``lim2n ui``.

``interpret`` reads the DESIGN.md sketch JSON (strokes and clicks in map metres) and returns
potential obstacles, routes, safety zones and goals. The browser UI (``lim2n.sketch.app``)
needs the ``ui`` extra and is imported only when used.
"""

from lim2n.sketch.strokes import (
    SketchConfig,
    SketchError,
    SketchItem,
    SketchResult,
    interpret,
    interpret_sketch,
    interpret_strokes,
    parse_sketch_json,
)

__all__ = [
    "SketchConfig",
    "SketchError",
    "SketchItem",
    "SketchResult",
    "interpret",
    "interpret_sketch",
    "interpret_strokes",
    "parse_sketch_json",
]
