"""Sketch layer: strokes and clicks on the map to constraints, routes and goals.

``interpret`` reads the DESIGN.md sketch JSON (strokes and clicks in map metres) and returns
potential obstacles, routes, safety zones and goals; :func:`lim2n.plan.fuse` joins them with
the parsed instruction. The browser UI that draws them is :mod:`lim2n.ui`.
"""

from lim2n.sketch.strokes import (
    SketchConfig,
    SketchError,
    SketchItem,
    SketchResult,
    interpret,
    interpret_strokes,
    parse_sketch_json,
)

__all__ = [
    "SketchConfig",
    "SketchError",
    "SketchItem",
    "SketchResult",
    "interpret",
    "interpret_strokes",
    "parse_sketch_json",
]
