"""The episodes the UI server holds, at most a few at once."""

from __future__ import annotations

import threading

from lim2n.ui.episode import Episode


class Runs:
    """The episodes the server holds, at most ``limit`` (finished ones make room first)."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self._runs: dict[str, Episode] = {}
        self._lock = threading.Lock()

    def add(self, ep: Episode) -> None:
        with self._lock:
            while len(self._runs) >= self.limit:
                done = [e for e in self._runs.values() if e.finished or not e.streaming]
                victim = min(done or self._runs.values(), key=lambda e: e.created)
                victim.stop_requested = True
                del self._runs[victim.id]
            self._runs[ep.id] = ep

    def get(self, run_id: str) -> Episode | None:
        with self._lock:
            return self._runs.get(run_id)
