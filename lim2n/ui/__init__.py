"""The browser UI: sketch on the map, click a goal, type or speak, and watch the robot run.

The server (:mod:`lim2n.ui.app`) needs the ``ui`` extra (FastAPI, uvicorn) and is imported
only when used; the rest — the scenario picker, the map picture, what the page is told of a
plan, and the episodes it streams — needs nothing beyond the base install.
"""
