"""Evaluate a policy on lim2n/Nav-v0: ``python evaluate.py --policy gap --episodes 20``.

``--policy`` is ``gap`` (reactive baseline), ``random`` or an SB3 model ``.zip`` from
``train.py``. Prints the rates and, with ``--out DIR``, writes ``DIR/results.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from lim2n.evaluation import evaluate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--policy", default="gap", help="gap, random, or path/to/model.zip")
    parser.add_argument("--config", default=None, help="env config YAML (default: built-in)")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000, help="first episode seed")
    parser.add_argument("--out", default=None, help="folder for results.json")
    args = parser.parse_args()
    result = evaluate(args.policy, args.config, args.episodes, args.seed)
    summary = {k: v for k, v in result.items() if k != "runs"}
    print(json.dumps(summary, indent=2))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
