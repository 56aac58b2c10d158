"""Sketch layer and browser UI (issue 6): strokes to constraints, ``lim2n ui``.

Not built yet: this package holds no code until the sketch-layer issue lands.
"""
