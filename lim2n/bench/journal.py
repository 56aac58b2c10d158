"""The benchmark's journal: each finished episode written as it arrives, for ``--resume``.

``OUT/episodes.jsonl`` starts with a header line naming the run (its settings and the
model's digest), then one JSON line per finished episode. A run that is stopped (Ctrl-C, a
lost worker, a lost machine) keeps every episode that finished; ``evaluate.py --resume OUT``
reads them back and runs only the ones missing. A line cut short by the stop is dropped.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path
from typing import IO, Any

from lim2n.config import ConfigError

NAME = "episodes.jsonl"
_FORMAT = "lim2n-benchmark-journal/1"
KEY = ("map", "scenario", "method", "test", "episode")
"""What names an episode of a run (its seed follows from ``episode``)."""

# Settings that say how a run is spread out, or where its model file lies (its digest names
# the model), not what it measures.
_HOW = ("workers", "model")


def key(row: dict[str, Any]) -> tuple[Any, ...]:
    """The episode ``row`` (a job or a result) names."""
    return tuple(row[k] for k in KEY)


def file_digest(path: str | Path) -> str:
    """SHA-256 of the file at ``path`` (hex), or "" when there is none."""
    p = Path(path)
    if not p.is_file():
        return ""
    h = hashlib.sha256()
    with p.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def identity(cfg: Any) -> dict[str, Any]:
    """What a run measures: its settings (an ``EvalConfig``) but how it is spread out and
    the model's path, and the digest of the model file when a method drives with it, so a
    changed model is not mixed with the old one's."""
    settings = {k: v for k, v in asdict(cfg).items() if k not in _HOW}
    settings["model_sha256"] = file_digest(cfg.model) if cfg.needs_model else ""
    # Through JSON, as the journal's header is read back: tuples as lists.
    out: dict[str, Any] = json.loads(json.dumps(settings))
    return out


def unfinished(folder: Path) -> bool:
    """Whether ``folder`` holds the journal of a run that did not finish (no report written
    after it)."""
    path, report = folder / NAME, folder / "summary.json"
    return path.is_file() and (
        not report.is_file() or report.stat().st_mtime < path.stat().st_mtime
    )


def header(folder: Path) -> dict[str, Any]:
    """The first line of ``folder``'s journal: ``run`` (:func:`identity`, what ``--resume``
    runs again) and ``model`` (the model's path then); a :class:`ConfigError` when there is
    no journal there."""
    path = folder / NAME
    if not path.is_file():
        raise ConfigError(
            f"--resume {folder}: no {NAME} there; resume the --out folder of a run that "
            "was stopped (runs from before the journal cannot be resumed)"
        )
    with path.open(encoding="utf-8") as fh:
        first = fh.readline()
    try:
        head = json.loads(first)
    except json.JSONDecodeError:
        head = None
    if not isinstance(head, dict) or head.get("format") != _FORMAT:
        raise ConfigError(f"--resume {folder}: {path} is not a benchmark journal")
    if not isinstance(head.get("run"), dict):
        raise ConfigError(f"--resume {folder}: {path} names no run")
    return head


def read(folder: Path, run: dict[str, Any]) -> list[dict[str, Any]]:
    """The finished episodes in ``folder``'s journal, which must be of the run ``run``
    (:func:`identity`); a :class:`ConfigError` that says what differs otherwise."""
    old = header(folder)["run"]
    path = folder / NAME
    lines = path.read_text(encoding="utf-8").split("\n")
    if old != run:
        changed = sorted(k for k in set(old) | set(run) if old.get(k) != run.get(k))
        raise ConfigError(
            f"--resume {folder}: that run measured something else (it differs in "
            f"{', '.join(changed)}); resume with the same settings and model, or start a new "
            "--out"
        )
    episodes = []
    for line in lines[1:]:
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # the line a stop cut short: that episode runs again
        if isinstance(row, dict) and all(k in row for k in KEY):
            episodes.append(row)
    # An episode that finished twice (a retried task) counts once.
    return list({key(r): r for r in episodes}.values())


class Journal:
    """Appends finished episodes to ``folder/episodes.jsonl``: a new journal for the run
    ``run`` (:func:`identity`) with the ``model`` path it used, or, with ``resume``, the old
    one continued. Each line is flushed to the OS as written: a killed process loses none;
    a machine that loses power may lose the last few."""

    def __init__(
        self, folder: Path, run: dict[str, Any], resume: bool = False, model: str = ""
    ) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.path = folder / NAME
        self._fh: IO[str] = self.path.open("a" if resume else "w", encoding="utf-8")
        if not resume:
            self._write({"format": _FORMAT, "run": run, "model": model})
        elif self.path.stat().st_size and not self.path.read_bytes().endswith(b"\n"):
            self._fh.write("\n")  # after a line cut short: start a fresh one

    def _write(self, row: dict[str, Any]) -> None:
        self._fh.write(json.dumps(row) + "\n")
        self._fh.flush()

    def add(self, result: dict[str, Any]) -> None:
        """Write one finished episode (flushed at once: a stop after this keeps it)."""
        self._write(result)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
