"""Learning curves: ``python benchmarks/plot_training.py RUN_DIR [RUN_DIR ...] --out PNG``.

With one run: the held-out evaluation (``RUN_DIR/eval.csv``: success, collision and the
three failure rates) and the training episodes' success and collision rates from
TensorBoard. With several: their held-out success and training success and collision rates
side by side.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def scalars(run: Path, tag: str) -> tuple[list[int], list[float]]:
    """Steps and values of one TensorBoard scalar across the run's event files."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    steps: list[int] = []
    values: list[float] = []
    for events in sorted((run / "tb").glob("*")):
        acc = EventAccumulator(str(events))
        acc.Reload()
        if tag in acc.Tags()["scalars"]:
            for e in acc.Scalars(tag):
                steps.append(e.step)
                values.append(e.value)
    return steps, values


def held_out(run: Path) -> tuple[list[int], list[dict[str, str]]]:
    """Steps and rows of the run's periodic held-out evaluation (``eval.csv``)."""
    path = run / "eval.csv"
    if not path.is_file():
        return [], []
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    return [int(r["timesteps"]) for r in rows], rows


def compare(runs: list[Path], out: Path) -> None:
    """Held-out success (``eval_episodes`` each), against env steps and, where ``eval.csv``
    has ``train_wall_s``, against hours, and training success and collision rates (last 100
    episodes) of several runs. A curriculum's training episodes
    are easier than the held-out ones, so only the first panel compares such runs fairly."""
    timed = all(rows and "train_wall_s" in rows[0] for _, rows in map(held_out, runs))
    fig, axes = plt.subplots(1, 4 if timed else 3, figsize=(20 if timed else 15, 3.6))
    ax0, ax1, ax2 = axes[:3]
    for run in runs:
        t, rows = held_out(run)
        ax0.plot(t, [100 * float(r["success_rate"]) for r in rows], marker=".", label=run.name)
        if timed:
            # Held-out success per hour of training (demonstrations and evaluations included).
            hours = [float(r["train_wall_s"]) / 3600 for r in rows]
            axes[3].plot(
                hours, [100 * float(r["success_rate"]) for r in rows], marker=".", label=run.name
            )
        for ax, tag in ((ax1, "episode/success"), (ax2, "episode/collision")):
            s, v = scalars(run, tag)
            ax.plot(s, [100 * x for x in v], label=run.name)
    ax0.set_title("held-out episodes: success")
    for ax, what in ((ax1, "success"), (ax2, "collision")):
        ax.set_title(f"training episodes: {what} (last 100 episodes)")
    for ax in axes:
        ax.set_xlabel("env steps")
        ax.set_ylabel("%")
        ax.set_ylim(-2, 102)
        ax.legend(fontsize=7)
    if timed:
        axes[3].set_title("held-out success per hour of wall time")
        axes[3].set_xlabel("hours (this machine)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("run", type=Path, nargs="+")
    parser.add_argument("--out", type=Path, default=Path("docs/images/training.png"))
    args = parser.parse_args()
    if len(args.run) > 1:
        compare(args.run, args.out)
        return
    args.run = args.run[0]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.6))
    t, rows = held_out(args.run)
    for key in ("success_rate", "collision", "alpha", "beta", "gamma", "timeout"):
        ax1.plot(t, [100 * float(r[key]) for r in rows], label=key, marker=".")
    ax1.set_title("held-out evaluation (20 episodes each)")
    ax1.set_xlabel("env steps")
    ax1.set_ylabel("%")
    ax1.set_ylim(-2, 102)
    ax1.legend(fontsize=7, ncol=3)
    s, v = scalars(args.run, "episode/success")
    ax2.plot(s, [100 * x for x in v], label="success (last 100 episodes)")
    s, v = scalars(args.run, "episode/collision")
    ax2.plot(s, [100 * x for x in v], label="collision (last 100 episodes)")
    ax2.set_title("training episodes")
    ax2.set_xlabel("env steps")
    ax2.set_ylabel("%")
    ax2.set_ylim(-2, 102)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
