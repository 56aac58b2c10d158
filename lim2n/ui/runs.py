"""The episodes the UI server holds, at most a few at once; a run still going is never dropped."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from lim2n.ui.episode import Episode
from lim2n.ui.guard import Overloaded


class Runs:
    """The episodes the server holds, at most ``limit``.

    A new run takes the place of a run that is over: finished, left by its watcher, or
    started and never watched for ``claim_seconds`` (the oldest first). When every place
    holds a run still going, the new run is refused (:class:`Overloaded`, 429); nobody's
    running episode is ever stopped to make room."""

    def __init__(
        self,
        limit: int,
        claim_seconds: float = 30.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.limit = limit
        self.claim_seconds = claim_seconds
        self._clock = clock
        self._runs: dict[str, Episode] = {}
        self._starting = 0
        """Places promised to runs whose env is being made."""
        self._lock = threading.Lock()

    def _over(self, ep: Episode) -> bool:
        if ep.over:
            return True
        return not ep.streaming and self._clock() - ep.created > self.claim_seconds

    @contextmanager
    def place(self) -> Iterator[Callable[[Episode], None]]:
        """A place for one new run, held while it starts: ``with runs.place() as put: ...
        put(episode)``. Overloaded (429) when none is free; the place is given back when
        the block ends without ``put``."""
        with self._lock:
            while len(self._runs) + self._starting >= self.limit:
                done = [e for e in self._runs.values() if self._over(e)]
                if not done:
                    raise Overloaded(
                        429,
                        f"all {self.limit} run places are taken by runs still going "
                        "(UIConfig.max_runs); try again when one of them ends",
                        retry_after=5,
                    )
                victim = min(done, key=lambda e: e.created)
                victim.leave()
                del self._runs[victim.id]
            self._starting += 1
        placed = False

        def put(ep: Episode) -> None:
            nonlocal placed
            with self._lock:
                self._runs[ep.id] = ep
                self._starting -= 1
                placed = True

        try:
            yield put
        finally:
            if not placed:
                with self._lock:
                    self._starting -= 1

    def get(self, run_id: str) -> Episode | None:
        with self._lock:
            return self._runs.get(run_id)

    def __len__(self) -> int:
        with self._lock:
            return len(self._runs)
