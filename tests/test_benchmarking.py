"""evaluate.py's benchmark: the summary.json contract, determinism, and --quick end to end."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lim2n.bench import EvalConfig, run_benchmark, summarise_runs, told_options, write_report
from lim2n.config import ConfigError
from lim2n.envs.scenarios import Scenario

ROOT = Path(__file__).parent.parent
RATES = ("success_rate", "alpha", "beta", "gamma", "collision", "timeout")


def planner_config(**kw: object) -> EvalConfig:
    base = {
        "scenarios": ("static",),
        "methods": ("planner_with_ci",),
        "tests": ("1", "2"),
        "extra_tests": (),
        "episodes": 2,
        "told": "expected",
        "workers": 1,
        "maps": ("apartment",),
    }
    base.update(kw)
    return EvalConfig(**base)  # type: ignore[arg-type]


def test_summary_follows_the_design_contract(tmp_path: Path) -> None:
    cfg = planner_config()
    results = run_benchmark(cfg, progress=False)
    summary = write_report(cfg, results, tmp_path)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    block = on_disk["static"]["planner_with_ci"]
    for key in RATES:
        assert 0.0 <= block[key] <= 1.0
        for t in ("1", "2"):
            assert 0.0 <= block["per_test"][t][key] <= 1.0
    assert block["episodes"] == 4 and block["per_test"]["1"]["episodes"] == 2
    assert (tmp_path / "results.md").read_text().startswith("# Benchmark results")
    for key in RATES:
        lo, hi = block[f"{key}_ci95"]
        assert 0.0 <= lo <= block[key] <= hi <= 1.0
    assert set(on_disk) == {"static", "per_map"}
    assert on_disk["per_map"]["apartment"]["static"]["planner_with_ci"]["episodes"] == 4
    assert block["paired"] == {}  # one method: nothing to pair with
    for name in (
        "success_static.png",
        "success_apartment.png",
        "gallery.png",
        "trajectories_apartment_static_1.png",
        "trajectories_apartment_static_2.png",
    ):
        assert (tmp_path / name).stat().st_size > 1000


def test_report_only_rewrites_the_report_from_the_episodes(tmp_path: Path) -> None:
    cfg = planner_config(tests=("1",), episodes=1)
    summary = write_report(cfg, run_benchmark(cfg, progress=False), tmp_path)
    (tmp_path / "summary.json").unlink()
    proc = subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), "--report-only", "--out", str(tmp_path),
         "--scenario", "static", "--method", "planner_with_ci", "--tests", "1",
         "--episodes", "1", "--map", "apartment"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(summary))
    missing = subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), "--report-only", "--out", str(tmp_path / "x")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert missing.returncode == 2 and "episodes.json: no such file" in missing.stderr


def test_methods_are_paired_on_the_same_episodes() -> None:
    cfg = planner_config(
        scenarios=("pedestrian",), methods=("lim2n", "planner_with_ci"), tests=("1",)
    )
    results = run_benchmark(cfg, progress=False)
    starts = {}
    for r in results:
        starts.setdefault((r["seed"]), set()).add(tuple(r["trail"][0]))
    assert all(len(s) == 1 for s in starts.values())  # every method started where the other did
    summary = summarise_runs(results)
    p = summary["pedestrian"]["lim2n"]["paired"]["planner_with_ci"]
    assert p["pairs"] == 2 and 0.0 <= p["p_mcnemar"] <= 1.0


def test_same_seeds_same_summary() -> None:
    cfg = planner_config(scenarios=("pedestrian",), tests=("1",))
    a = summarise_runs(run_benchmark(cfg, progress=False), cfg.tests)
    b = summarise_runs(run_benchmark(cfg, progress=False), cfg.tests)
    assert a == b


def test_rl_without_ci_is_told_only_the_target() -> None:
    test = Scenario.load("static").test(5)
    full = told_options("lim2n", test, "apartment", "expected", "rules")
    bare = told_options("rl_without_ci", test, "apartment", "expected", "rules")
    assert len(full["constraints"]) == 2 and len(full["mission"].via) == 1
    assert bare["constraints"] == [] and bare["mission"].via == ()
    assert bare["mission"].goal == full["mission"].goal


def test_bad_config_and_missing_model_are_clear() -> None:
    with pytest.raises(ValueError, match="unknown method 'human'"):
        EvalConfig(methods=("human",))

    with pytest.raises(ConfigError, match="no such file"):
        run_benchmark(EvalConfig(model="nowhere.zip", episodes=1), progress=False)


def test_shipped_model_drives_a_benchmark_test_to_the_goal() -> None:
    from dataclasses import replace

    import gymnasium as gym

    from lim2n.metrics import run_episode
    from lim2n.policies.registry import load_policy
    from lim2n.policies.sac import run_env_config

    model = ROOT / "models" / "sac_lim2n.zip"
    cfg = run_env_config(model)
    assert cfg is not None, "models/config.yaml (the run config) must sit beside the model"
    assert "path" in cfg.observation.types
    env = gym.make(
        "lim2n/Benchmark-v0", scenario="static", test=5, config=replace(cfg, max_steps=900)
    )
    act = load_policy(str(model), env)
    runs = [run_episode(env, act, seed=s) for s in range(3)]
    # Test 5: round the carpet, clear of the box, past the bookshelf, to the sofa (success
    # means no alpha, beta or gamma on the way).
    assert sum(r["success"] for r in runs) >= 2, runs


def test_quick_benchmark_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "quick"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), "--quick", "--out", str(out), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"static", "pedestrian", "crowd", "per_map"}
    assert set(summary["per_map"]) == {"apartment", "studio"}
    assert set(summary["static"]) == {"lim2n", "rl_without_ci", "planner_with_ci"}


def test_every_method_meets_the_benchmarks_pedestrians() -> None:
    from lim2n.bench.runner import policy_view
    from lim2n.envs.config import EnvConfig

    trained = EnvConfig.load(
        {
            "goal_tolerance": 0.5,
            "pedestrians": {"orca_robot_margin": 0.0, "count": 1},
            "observation": {"types": {"scan": {"sectors": 90}, "goal": {}}},
            "robot": {"v_max": 0.5},
        }
    )
    view = policy_view(trained)
    assert view.observation == trained.observation and view.robot == trained.robot
    assert view.pedestrians == EnvConfig().pedestrians
    assert view.goal_tolerance == EnvConfig().goal_tolerance


def test_env_settings_reach_every_episode_and_the_report(tmp_path: Path) -> None:
    plain = run_benchmark(planner_config(tests=("1",), episodes=1), progress=False)
    cfg = planner_config(tests=("1",), episodes=1, env=("goal_tolerance=1.5",))
    loose = run_benchmark(cfg, progress=False)
    assert plain[0]["success"] and loose[0]["success"]
    assert loose[0]["time_s"] < plain[0]["time_s"] - 1.0  # done 1.2 m sooner
    write_report(cfg, loose, tmp_path)
    assert "env: `goal_tolerance=1.5`" in (tmp_path / "results.md").read_text()
    with pytest.raises(ValueError, match="may not change lidar"):
        EvalConfig(env=("lidar.num_beams=90",))
    with pytest.raises(ConfigError, match=r"pedestrians\.cuont"):
        EvalConfig(env=("pedestrians.cuont=1",))


def test_seeds_benchmark_pools_the_unseen_maps_and_sums_up_the_seeds(
    tmp_path: Path, capsys
) -> None:
    module = _script("seeds_benchmark")

    def cell(success: float, episodes: int = 100) -> dict:
        rates = {k: 0.0 for _, k, _ in module.COLUMNS}
        return {**rates, "success_rate": success, "collision": 1 - success, "episodes": episodes}

    def summary(apartment: float, unseen: float) -> dict:
        per_map = {m: {"crowd": {"lim2n": cell(unseen)}} for m in module.UNSEEN}
        per_map["doorway_flat"]["crowd"]["lim2n"] = cell(unseen - 0.3, episodes=50)
        per_map["apartment"] = {"crowd": {"lim2n": cell(apartment)}}
        tests = {"follow": cell(0.5), "guide": cell(0.7)}
        return {"crowd": {"lim2n": {**cell(0.6), "per_test": tests}}, "per_map": per_map}

    for name, s in (("seed-0", summary(0.8, 0.9)), ("seed-1", summary(0.6, 0.7))):
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps(s))
    f = module.figures(summary(0.8, 0.9), "crowd", "lim2n")
    # Weighted by episodes: (100 * 0.9 + 100 * 0.9 + 50 * 0.6) / 250.
    assert f["unseen success"] == pytest.approx(0.84) and f["apartment success"] == 0.8
    assert f["follow"] == 0.5 and f["guide"] == 0.7
    assert module.main([str(tmp_path / "seed-0"), str(tmp_path / "seed-1")]) == 0
    out = capsys.readouterr().out
    assert "| crowd | seed-0 | 84 |" in out and "| crowd | mean ± sd | 74 ± 14 |" in out
    assert module.main([str(tmp_path / "missing")]) == 2


def test_paired_runs_pairs_episodes_and_counts_who_got_better(tmp_path: Path, capsys) -> None:
    module = _script("paired_runs")

    def episode(seed: int, success: bool, people: bool = False, time_s: float = 10.0) -> dict:
        return {
            "map": "studio", "scenario": "crowd", "method": "lim2n", "test": "1",
            "seed": seed, "task": "goto", "success": success, "collision": people,
            "collision_pedestrian": people, "time_s": time_s,
        }  # fmt: skip

    # Base: 2 of 4 succeed, 2 hit a person; new: 3 of 3 succeed (seed 3 not run).
    base = [episode(0, True), episode(1, False, True), episode(2, False, True), episode(3, True)]
    new = [episode(0, True, time_s=12.0), episode(1, True), episode(2, True)]
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "episodes.json").write_text(json.dumps(base))
    (tmp_path / "new").mkdir()  # a stopped run: only its journal, the run line first
    lines = [{"format": "lim2n-benchmark-journal/1", "run": {}}, *new]
    (tmp_path / "new" / "episodes.jsonl").write_text("\n".join(map(json.dumps, lines)))
    groups, base_only, new_only = module.pair(base, module.load(tmp_path / "new"))
    assert (base_only, new_only) == (1, 0) and len(groups[("crowd", "lim2n")]) == 3
    assert module.main([str(tmp_path / "base"), str(tmp_path / "new")]) == 0
    out = capsys.readouterr().out
    # Success 33.3 -> 100 on the 3 pairs: 2 better, none worse; people 66.7 -> 0: 2 better.
    row = next(line for line in out.splitlines() if line.startswith("| crowd lim2n"))
    assert "| 3 | 33.3 → 100.0 | 2 / 0 (0.5) | 66.7 → 0.0 | 2 / 0 (0.5) |" in row
    assert row.endswith("| 10.0 → 10.7 |")  # mean time of the successes: (12 + 10 + 10) / 3
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "episodes.json").write_text(json.dumps([episode(9, True)]))
    assert module.main([str(tmp_path / "base"), str(tmp_path / "other")]) == 2
    assert "no episode" in capsys.readouterr().err
    assert module.main([str(tmp_path / "base"), str(tmp_path / "missing")]) == 2
    with pytest.raises(ValueError, match="twice"):
        module.pair(base + base[:1], new)


def _script(name: str):
    """A script of benchmarks/ as a module (they import their neighbours by name)."""
    import importlib.util

    folder = Path(__file__).parents[1] / "benchmarks"
    sys.path.insert(0, str(folder))
    try:
        spec = importlib.util.spec_from_file_location(name, folder / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # a dataclass looks its module up there
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(folder))
    return module


def test_people_avoidable_finds_an_escape_only_where_there_is_room_and_time() -> None:
    import numpy as np

    from lim2n.envs.robot import RobotConfig

    module = _script("people_avoidable")
    robot = RobotConfig()

    def record(walls: np.ndarray, heading: float = 0.0) -> list[dict]:
        # A robot standing at the origin; a person walking at it along x at 1 m/s, who
        # touches it at step 16 (2 m - 1.6 m < the 0.45 m of the two bodies).
        return [
            {"pose": (0.0, 0.0, heading), "vel": (0.0, 0.0, 0.0), "pr": np.array([0.25]),
             "pxy": np.array([[2.0 - 0.1 * k, 0.0]]), "pv": np.array([[-1.0, 0.0]]),
             "walls": walls}
            for k in range(17)
        ]  # fmt: skip

    free = record(np.zeros((0, 2)))
    # 1.6 s ahead a held turn gets the robot out of the way; 1 s is too late from a stand.
    assert module.escapes(free, 16, 16, robot, 0.1) == {"held": True, "changed": True}
    assert module.escapes(free, 16, 10, robot, 0.1) == {"held": False, "changed": False}
    # Boxed in by a ring of scan points 0.1 m off its body, it has nowhere to go.
    angles = np.linspace(0.0, 2 * np.pi, 72, endpoint=False)
    ring = 0.3 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    assert module.escapes(record(ring), 16, 16, robot, 0.1) == {"held": False, "changed": False}
    # Facing a wall 0.8 m to its left at 1 rad: no held command gets clear of both the wall
    # and the walker, one changed half way does.
    wall = np.stack([np.linspace(-3.0, 3.0, 121), np.full(121, 0.8)], axis=1)
    assert module.escapes(record(wall, 1.0), 16, 16, robot, 0.1) == {
        "held": False,
        "changed": True,
    }


def test_targets_says_which_issue_20_target_is_met_and_by_how_much(tmp_path: Path, capsys) -> None:
    module = _script("targets")

    def cell(success: float, people: float = 0.0, episodes: int = 100) -> dict:
        return {"success_rate": success, "collision": 1 - success, "alpha": 0.0, "beta": 0.0,
                "gamma": 0.0, "collision_pedestrian": people, "episodes": episodes}  # fmt: skip

    def summary(scenarios: dict[str, float]) -> dict:
        out: dict = {"per_map": {}}
        for sc, success in scenarios.items():
            tests = {"follow": cell(success - 0.1), "guide": cell(success)}
            out[sc] = {"lim2n": {**cell(success, people=0.04), "per_test": tests}}
            for m in ("apartment", "doorway_flat", "l_flat", "studio"):
                out["per_map"].setdefault(m, {})[sc] = {"lim2n": cell(success)}
        return out

    (tmp_path / "static.json").write_text(json.dumps(summary({"static": 0.97})))
    (tmp_path / "vip.json").write_text(json.dumps(summary({"static": 0.5})))
    (tmp_path / "people.json").write_text(json.dumps(summary({"pedestrian": 0.9, "crowd": 0.6})))
    args = ["--static", str(tmp_path / "static.json"), "--people", str(tmp_path / "people.json")]
    assert module.main(args) == 0
    out = capsys.readouterr().out
    assert "| unseen maps, Static: success | 97.0% | ≥ 90% | met |" in out
    assert "| unseen maps, Static: collisions | 3.0% | ≤ 5% | met |" in out
    assert "| Crowd: success | 60.0% | ≥ 85% | short by 25.0 points |" in out
    assert "| Pedestrian: collisions with people | 4.0% | ≤ 5% | met |" in out
    assert "| following, Pedestrian | 80.0% | ≥ 90% | short by 10.0 points |" in out
    assert "| guiding, Static | 97.0% | ≥ 90% | met |" in out
    # The Static run given as --people has no Pedestrian: named, exit status 2.
    assert module.main(["--static", args[1], "--people", args[1]]) == 2
    assert "lacks 'pedestrian'" in capsys.readouterr().err
    assert module.main(["--static", str(tmp_path / "missing.json"), "--people", args[3]]) == 2
    assert "cannot read a summary" in capsys.readouterr().err
    # --vip replaces Static's following and guiding, and nothing else.
    assert module.main([*args, "--vip", str(tmp_path / "vip.json")]) == 0
    out = capsys.readouterr().out
    assert "| following, Static | 40.0% | ≥ 90% | short by 50.0 points |" in out
    assert "| unseen maps, Static: success | 97.0% | ≥ 90% | met |" in out
