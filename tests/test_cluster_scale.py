"""The benchmark spread out: its journal and --resume, and Ray (a local runtime and a real
two-CPU cluster that the tests start with ``ray start --head`` and stop with ``ray stop``)."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import re
import shutil
import socket
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from test_train_eval import evaluate_main

ROOT = Path(__file__).resolve().parents[1]
# A small sweep with both kinds of method (the planner, and the SAC model that travels to
# the workers): 2 maps x 2 scenarios x 2 tests x 2 methods x 1 episode.
SWEEP = [
    "--quick",
    "--scenario", "static", "pedestrian",
    "--method", "lim2n", "planner_with_ci",
    "--tests", "1", "follow",
    "--no-progress",
]  # fmt: skip
EPISODES = 16
evaluate = evaluate_main  # evaluate.py's main in this process: exit status, stderr


def journal_lines(folder: Path) -> list[str]:
    return (folder / "episodes.jsonl").read_text().splitlines()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sweep on the local process pool: the reference."""
    out = tmp_path_factory.mktemp("local")
    code, err = evaluate([*SWEEP, "--out", str(out)])
    assert code == 0, err
    return out


def test_every_episode_is_in_the_journal(local_run: Path) -> None:
    lines = journal_lines(local_run)
    head = json.loads(lines[0])
    assert head["format"] == "lim2n-benchmark-journal/1"
    assert head["run"]["scenarios"] == ["static", "pedestrian"] and head["run"]["model_sha256"]
    assert len(lines) == 1 + EPISODES


def test_resume_runs_only_what_is_missing(local_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "stopped"
    shutil.copytree(local_run, out)
    lines = journal_lines(local_run)
    # Stopped after 5 episodes, in the middle of writing the sixth.
    (out / "episodes.jsonl").write_text("\n".join(lines[:6]) + "\n" + lines[6][:40])
    (out / "summary.json").unlink()
    code, err = evaluate(["--resume", str(out), "--no-progress", "--workers", "1"])
    assert code == 0, err
    assert (out / "summary.json").read_text() == (local_run / "summary.json").read_text()
    rows = journal_lines(out)[1:]
    assert rows[5] == lines[6][:40]  # the cut line stays, unread
    assert len([json.loads(x) for x in rows[:5] + rows[6:]]) == EPISODES  # 5 kept + 11 run


def test_resume_refuses_other_settings_and_missing_journals(
    local_run: Path, tmp_path: Path
) -> None:
    code, err = evaluate(["--resume", str(local_run), "--episodes", "2"])
    assert code == 2 and "differs in episodes" in err
    code, err = evaluate(["--resume", str(tmp_path)])
    assert code == 2 and "no episodes.jsonl there" in err
    code, err = evaluate(["--resume", str(local_run), "--out", str(tmp_path)])
    assert code == 2 and "leave out --out" in err


def test_a_stopped_run_is_not_written_over(local_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "stopped"
    shutil.copytree(local_run, out)
    (out / "summary.json").unlink()  # as a stop leaves it: a journal, no report
    code, err = evaluate([*SWEEP, "--out", str(out)])
    assert code == 2 and f"--resume {out}" in err
    assert len(journal_lines(out)) == 1 + EPISODES  # nothing lost


def test_a_checkpoints_run_config_travels_with_it(tmp_path: Path) -> None:
    from lim2n.bench.ray_runner import _materialise, model_blob

    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "config.yaml").write_text("seed: 3\n")
    (run / "checkpoints" / "model_10_steps.zip").write_bytes(b"zip")
    blob = model_blob(str(run / "checkpoints" / "model_10_steps.zip"))
    assert blob["config"] == b"seed: 3\n"
    path = Path(_materialise(blob))
    assert path.read_bytes() == b"zip" and (path.parent / "config.yaml").read_text() == "seed: 3\n"


def test_ray_addresses_that_cannot_work_are_refused_at_once(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # free: nothing listens there once closed
    code, err = evaluate([*SWEEP, "--out", str(tmp_path), "--ray", f"127.0.0.1:{port}"])
    assert code == 2 and "nothing answers there" in err
    code, err = evaluate([*SWEEP, "--out", str(tmp_path), "--ray", "no-port"])
    assert code == 2 and "not an address" in err


class FakeRay:
    """Ray's init and shutdown as connect uses them, failing ``fails`` times first."""

    def __init__(self, fails: int, message: str) -> None:
        self.fails, self.message, self.inits, self.shutdowns = fails, message, 0, 0

    def is_initialized(self) -> bool:
        return False

    def init(self, **_: Any) -> None:
        self.inits += 1
        if self.inits <= self.fails:
            raise RuntimeError(self.message)

    def shutdown(self) -> None:
        self.shutdowns += 1


DIED = [
    "Initialization failure from server: Traceback (most recent call last): File "
    '"proxier.py", line 757, in Datapath raise RuntimeError( RuntimeError: Starting Ray '
    "client server failed. See ray_client_server_23000.err for detailed logs.",
    "Initialization failure from server: Traceback (most recent call last): File "
    '"proxier.py", line 750, in Datapath if not self.proxy_manager.start_specific_server( '
    '^^^ File "proxier.py", line 387, in start_specific_server cmd = psutil_proc.cmdline() '
    "psutil.ZombieProcess: PID still exists but it's a zombie (pid=19865)",
]  # what Ray said here when the per-client server died at start (ray-project/ray#63202)


@pytest.mark.parametrize("message", DIED)
@pytest.mark.parametrize("fails, inits, joined", [(1, 2, True), (5, 3, False)])
def test_a_client_server_that_dies_at_start_is_tried_again(
    monkeypatch: pytest.MonkeyPatch, message: str, fails: int, inits: int, joined: bool
) -> None:
    from lim2n import cluster

    fake = FakeRay(fails, message)
    monkeypatch.setattr(cluster, "import_ray", lambda: fake)
    monkeypatch.setattr(cluster, "check_address", lambda address: None)
    monkeypatch.setattr(cluster, "time", SimpleNamespace(sleep=lambda s: None))
    if joined:
        assert cluster.connect("ray://h:1", workers=1) == (fake, True)
    else:
        with pytest.raises(ConnectionError, match=r"cannot join a Ray cluster there"):
            cluster.connect("ray://h:1", workers=1)
    assert (fake.inits, fake.shutdowns) == (inits, fails if joined else inits)


@pytest.mark.parametrize(
    "address, message",
    [("ray://h:1", "version mismatch"), ("h:1", DIED[0]), ("local", DIED[0])],
)
def test_other_join_failures_are_not_tried_again(
    monkeypatch: pytest.MonkeyPatch, address: str, message: str
) -> None:
    """Another failure of a Ray Client join, or any failure joining a cluster's GCS or
    starting Ray here: reported at once, with what Ray raised."""
    from lim2n import cluster

    fake = FakeRay(1, message)
    monkeypatch.setattr(cluster, "import_ray", lambda: fake)
    monkeypatch.setattr(cluster, "check_address", lambda address: None)
    with pytest.raises(ConnectionError, match=f"RuntimeError: {re.escape(message)}"):
        cluster.connect(address, workers=1)
    assert (fake.inits, fake.shutdowns) == (1, 1)


def test_ray_local_gives_the_local_summary(local_run: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    code, err = evaluate([*SWEEP, "--out", str(tmp_path), "--ray", "local"])
    assert code == 0, err
    assert (tmp_path / "summary.json").read_text() == (local_run / "summary.json").read_text()


CLIENT: list[str] = []
"""The cluster's Ray Client address (``ray://``), once the cluster fixture started it."""


@pytest.fixture(scope="module")
def cluster() -> Any:
    """A real Ray cluster on 127.0.0.1 with 2 CPUs, started and stopped by the test."""
    pytest.importorskip("ray")
    from lim2n.cluster import cluster_here

    # The cluster's processes get a plain environment, not this test process's. (The Ray
    # Client server's per-client process that sometimes died at start, in issue 20's
    # session 6 and on CI, is Ray's fork race, ray-project/ray#63202; connect tries again.)
    keep = ("PATH", "HOME", "TMPDIR", "LANG", "LC_ALL", "USER", "VIRTUAL_ENV")
    plain = {k: os.environ[k] for k in keep if k in os.environ}
    with contextlib.ExitStack() as stack:
        try:
            address, client = stack.enter_context(cluster_here(cpus=2, env=plain, timeout=180))
        except RuntimeError as exc:  # no ray command, or a cluster that ray stop would end
            pytest.skip(str(exc))
        CLIENT[:] = [client]
        yield address


def test_a_cluster_gives_the_local_summary_and_resumes(
    cluster: str, local_run: Path, tmp_path: Path
) -> None:
    code, err = evaluate([*SWEEP, "--out", str(tmp_path), "--ray", cluster])
    assert code == 0, err
    assert (tmp_path / "summary.json").read_text() == (local_run / "summary.json").read_text()
    lines = journal_lines(tmp_path)
    (tmp_path / "episodes.jsonl").write_text("\n".join(lines[:4]) + "\n")
    code, err = evaluate(["--resume", str(tmp_path), "--no-progress", "--ray", cluster])
    assert code == 0, err
    assert (tmp_path / "summary.json").read_text() == (local_run / "summary.json").read_text()


def _client_server_logs() -> str:
    """The end of each Ray Client server's stderr in the cluster's session logs: what a
    per-client server that exited at start said (Ray's own error names only the file)."""
    logs = Path(os.environ.get("TMPDIR", "/tmp"), "ray", "session_latest", "logs")
    tails = [f"{f.name}: {f.read_text(errors='replace')[-1500:]}"
             for f in sorted(logs.glob("ray_client_server*.err"))]  # fmt: skip
    return "\n".join(tails) or f"no ray_client_server*.err in {logs}"


def test_ray_client_gives_the_local_summary(cluster: str, local_run: Path, tmp_path: Path) -> None:
    code, err = evaluate([*SWEEP, "--out", str(tmp_path), "--ray", CLIENT[0]])
    assert code == 0, f"{err}\n{_client_server_logs()}"
    assert (tmp_path / "summary.json").read_text() == (local_run / "summary.json").read_text()


def test_a_failed_ray_client_join_leaves_ray_usable_here(cluster: str) -> None:
    """``ray://`` at the cluster's GCS port (a gRPC server that is not Ray Client) gets a
    clear error, and Ray still joins the cluster from this process afterwards: a failed Ray
    Client join used to leave client mode on, so every later ray.init here died on an
    AssertionError inside Ray (CI, 2026-12-17: two more tests failed after one). It takes
    about 30 s: Ray Client's own tries before it gives up."""
    from lim2n.cluster import connect

    with pytest.raises(ConnectionError, match="cannot join a Ray cluster there"):
        connect(f"ray://{cluster}", workers=1)
    ray, started = connect(cluster, workers=1)
    try:
        assert started and ray.is_initialized()
        assert ray.get(ray.remote(lambda: 7).remote()) == 7
    finally:
        ray.shutdown()


def test_a_dead_workers_task_is_retried(cluster: str, tmp_path: Path) -> None:
    from lim2n.bench import EvalConfig, jobs
    from lim2n.bench.ray_runner import run_on_ray
    from lim2n.bench.runner import _run

    cfg = EvalConfig.load(
        ROOT / "configs" / "eval" / "quick.yaml",
        {"scenarios": ["static"], "methods": ["planner_with_ci"], "tests": ["1"],
         "extra_tests": []},
    )  # fmt: skip
    todo = jobs(cfg)
    marker = tmp_path / "died"
    results: list[dict[str, Any]] = []
    run_on_ray(todo, cluster, 2, None, results.append, episode=_run, fail_once=str(marker))
    assert marker.is_file()  # a worker died in its first task...
    assert sorted(r["map"] for r in results) == sorted(j["map"] for j in todo)  # ...none lost


TINY_RUN = """\
total_steps: 200
n_envs: 1
vec_env: dummy
checkpoint_every: 1000
eval_every: 100
eval_episodes: 2
env: {max_steps: 50}
sac: {learning_starts: 50, batch_size: 16, buffer_size: 1000, net_arch: [16, 16]}
"""


def train_main(argv: list[str]) -> tuple[int, str, str]:
    """train.py's main in this process: its exit status, stdout and stderr."""
    spec = importlib.util.spec_from_file_location("lim2n_train_scale", ROOT / "train.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = module.main(argv)
    return code, out.getvalue(), err.getvalue()


def seeds_run(tmp_path: Path, name: str, *extra: str) -> Path:
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY_RUN)
    argv = ["--config", str(config), "--out-dir", str(tmp_path), "--run-name", name]
    code, out, err = train_main([*argv, "--seeds", "0", "1", "--no-progress", *extra])
    assert code == 0, err
    assert "best success: " in out and "over 2 seeds" in out
    return tmp_path / name


def check_seed_folders(parent: Path) -> dict[str, Any]:
    for k in (0, 1):
        run = parent / f"seed-{k}"
        assert (run / "model.zip").is_file() and (run / "eval.csv").is_file()
        saved = (run / "config.yaml").read_text()
        assert f"seed: {k}\n" in saved and f"run_name: seed-{k}\n" in saved
        assert f"out_dir: {parent}\n" in saved
    summary: dict[str, Any] = json.loads((parent / "seeds.json").read_text())
    assert set(summary["seeds"]) == {"0", "1"}
    assert summary["seeds"]["0"]["evaluations"] == 2 and summary["best_success"]["n"] == 2
    return summary


def test_seeds_train_one_after_another_without_ray(tmp_path: Path) -> None:
    check_seed_folders(seeds_run(tmp_path, "local"))
    code, _, err = train_main(["--seeds", "0", "--seed", "3"])
    assert code == 2 and "leave out --resume and --seed" in err
    code, _, err = train_main(["--ray", "local"])
    assert code == 2 and "give --seeds" in err
    config = tmp_path / "tiny.yaml"
    code, _, err = train_main(
        ["--config", str(config), "--out-dir", str(tmp_path), "--run-name", "local",
         "--seeds", "1", "2"]
    )  # fmt: skip
    assert code == 2 and "already has seed-1" in err
    # Another seed beside them: seeds.json sums up all three.
    code, _, err = train_main(
        ["--config", str(config), "--out-dir", str(tmp_path), "--run-name", "local",
         "--seeds", "2", "--no-progress"]
    )  # fmt: skip
    assert code == 0, err
    summary = json.loads((tmp_path / "local" / "seeds.json").read_text())
    assert set(summary["seeds"]) == {"0", "1", "2"} and summary["best_success"]["n"] == 3


def test_seeds_on_a_cluster_come_back_as_run_folders(cluster: str, tmp_path: Path) -> None:
    summary = check_seed_folders(seeds_run(tmp_path, "ray", "--ray", cluster))
    assert not list((tmp_path / "ray").rglob("*replay_buffer*"))  # left on the workers
    local = check_seed_folders(seeds_run(tmp_path, "here"))
    assert summary == local  # the same seeds, the same held-out scores
