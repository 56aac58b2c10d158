"""Counts failed Ray Client joins (``ray://``): a bare ray.init against lim2n's connect.

:func:`lim2n.cluster.connect` tries a join again when Ray's per-client server died at start
(ray-project/ray#63202).

Run: ``python benchmarks/ray_client_joins.py [--joins 30] [--busy 2]``. It starts a cluster
on 127.0.0.1 (``ray start --head``, stopped after), joins it ``--joins`` times each way, one
task per join, and prints how many joins failed each way, with what, and how many tries
connect made. ``--busy N`` keeps N spinning processes beside it (the failure is a race,
commoner on a loaded machine). It refuses to run while another Ray cluster runs here (its
``ray stop`` would end it).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import multiprocessing
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lim2n import cluster  # noqa: E402
from lim2n.cluster import CLIENT_SERVER_DIED, cluster_here, connect  # noqa: E402


def spin() -> None:  # a busy core
    while True:
        pass


def join_raw(ray: object, address: str) -> None:
    ray.init(address=address, log_to_driver=False)  # type: ignore[attr-defined]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--joins", type=int, default=30, help="joins each way")
    parser.add_argument("--busy", type=int, default=2, help="spinning processes beside it")
    args = parser.parse_args()
    import ray

    with contextlib.ExitStack() as stack:
        try:
            _, address = stack.enter_context(cluster_here(cpus=2))
        except RuntimeError as exc:
            print(f"ray_client_joins.py: {exc}")
            return 2
        busy = [multiprocessing.Process(target=spin, daemon=True) for _ in range(args.busy)]
        for p in busy:
            p.start()
            stack.callback(p.terminate)
        tries = [0]
        init = cluster._init

        def counted(*a: object) -> None:  # connect's every try, to count the retries
            tries[0] += 1
            init(*a)  # type: ignore[arg-type]

        cluster._init = counted  # type: ignore[assignment]
        print(f"{args.joins} joins each way at {address}, {args.busy} busy processes beside")
        for way in ("ray.init, once", "lim2n.cluster.connect"):
            why: collections.Counter[str] = collections.Counter()
            t0 = time.perf_counter()
            for _ in range(args.joins):
                try:
                    if way == "ray.init, once":
                        join_raw(ray, address)
                    else:
                        connect(address, workers=1)
                    assert ray.get(ray.remote(lambda: 1).remote()) == 1
                except Exception as exc:
                    text = " ".join(str(exc).split())
                    died = [m for m in CLIENT_SERVER_DIED if m in text]
                    why[f"server died at start ({died[0]})" if died else text[:120]] += 1
                finally:
                    ray.shutdown()
            wall = time.perf_counter() - t0
            failed = sum(why.values())
            made = f", {tries[0]} tries" if way != "ray.init, once" else ""
            print(
                f"  {way:24s} {args.joins - failed:3d} of {args.joins} joined{made}  ({wall:.0f} s)"
            )
            for text, n in why.most_common():
                print(f"    {n:3d} failed: {text}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
