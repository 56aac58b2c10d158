"""The language corpus: its files load, its gold labels name real things, its splits hold out
what they say, its generator is deterministic and its scorer runs (accuracy is measured by
benchmarks/bench_language.py, never asserted here)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from lim2n.envs.static_map import StaticMap

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "language"
BENCH = ROOT / "benchmarks"
FILES = ("dev", "heldout_templates", "heldout_map", "heldout_handwritten")
TASKS = {"goto", "follow", "guide"}
KINDS = {"potential_obstacle", "safety_zone"}
REASONS = {"ambiguous", "unknown_place", "goal_avoided", "bad_distance"}


def _module(name: str) -> ModuleType:
    if str(BENCH) not in sys.path:
        sys.path.insert(0, str(BENCH))
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def corpus() -> ModuleType:
    return _module("language_corpus")


@pytest.fixture(scope="module")
def splits(corpus: ModuleType) -> dict[str, list[dict[str, Any]]]:
    return {name: corpus.load_jsonl(DATA / f"{name}.jsonl") for name in FILES}


def _map(corpus: ModuleType, ref: str) -> StaticMap:
    return StaticMap.load(corpus.map_ref_path(ref))


def test_maps_load_and_differ_from_the_apartment(corpus: ModuleType) -> None:
    apartment = StaticMap.load("apartment")
    names = {o.name for o in apartment.objects}
    for ref in (corpus.MAPS["home"], corpus.MAPS["station"]):
        smap = _map(corpus, ref)
        assert smap.regions and smap.people and len(smap.objects) >= 15
        assert len({o.name for o in smap.objects} - names) >= 10
        assert not {p.name for p in smap.people} & {p.name for p in apartment.people}
    assert "heldout" in corpus.MAPS[corpus.HELDOUT_MAP]


def test_corpus_sizes(splits: dict[str, list[dict[str, Any]]]) -> None:
    lines = [line for split in splits.values() for line in split]
    assert len(lines) >= 1000
    assert len(splits["heldout_handwritten"]) >= 150
    assert len({line["map"] for line in lines}) >= 3
    assert len({line["map"] for line in splits["heldout_handwritten"]}) == 3
    ids = [line["id"] for line in lines]
    assert len(ids) == len(set(ids))


def test_every_gold_label_names_things_on_its_map(
    corpus: ModuleType, splits: dict[str, list[dict[str, Any]]]
) -> None:
    maps: dict[str, StaticMap] = {}
    for split, lines in splits.items():
        for line in lines:
            where = f"{split} {line['id']}: {line['text']!r}"
            smap = maps.setdefault(line["map"], _map(corpus, line["map"]))
            places = {o.name for o in smap.objects} | {r.name for r in smap.regions}
            visible = {o.name for o in smap.objects if o.laser_visible}
            g = line["gold"]
            assert isinstance(line["text"], str) and line["text"].strip(), where
            assert g["task"] in TASKS, where
            assert g["vip"] is None or g["vip"] in {p.id for p in smap.people}, where
            assert (g["vip"] is None) == (g["task"] == "goto"), where
            names = [g["goal"], g["pickup"], *g["via"], *g["candidates"]]
            names += [c["name"] for c in g["constraints"]]
            for name in names:
                assert name is None or name in places, f"{where}: {name!r} not on the map"
            for c in g["constraints"]:
                assert c["kind"] in KINDS and c["margin"] >= 0.0, where
                assert (c["kind"] == "safety_zone") == (c["name"] in visible), where
            if g["task"] == "follow":
                assert g["goal"] is None and g["pickup"] is None, where
            assert g["pickup"] is None or g["pickup"] not in [g["goal"], *g["via"]], where
            assert g["clarify"] == (g["clarify_reason"] is not None), where
            assert g["clarify_reason"] is None or g["clarify_reason"] in REASONS, where
            if g["clarify_reason"] == "ambiguous":
                assert len(g["candidates"]) >= 2, where
            if not g["clarify"]:
                assert g["goal"] is not None or g["task"] == "follow", where


def test_every_plan_can_be_carried_out_as_said(
    corpus: ModuleType, splits: dict[str, list[dict[str, Any]]]
) -> None:
    """No goal, via point or pick-up place lies within what the same line keeps away from
    (else the right answer would be a question, not the gold plan)."""
    vocabs = {corpus.MAPS[k]: corpus.vocab(k) for k in corpus.MAPS}
    for split, lines in splits.items():
        for line in lines:
            assert corpus.feasible(line["gold"], vocabs[line["map"]], 0.45), (split, line["id"])


def test_splits_hold_out_templates_and_the_map(
    corpus: ModuleType, splits: dict[str, list[dict[str, Any]]]
) -> None:
    templates = {name: {line["template"] for line in lines} for name, lines in splits.items()}
    assert not templates["dev"] & templates["heldout_templates"]
    assert templates["heldout_templates"] == {t.id for t in corpus.HELDOUT_TEMPLATES}
    assert templates["heldout_map"] <= templates["dev"]
    held_map = corpus.MAPS[corpus.HELDOUT_MAP]
    for name in ("dev", "heldout_templates"):
        assert held_map not in {line["map"] for line in splits[name]}
    assert {line["map"] for line in splits["heldout_map"]} == {held_map}
    # No instruction of dev is also held out (the same words on another map are another case).
    texts = {
        name: {(line["map"], line["text"].lower()) for line in lines}
        for name, lines in splits.items()
    }
    for held in FILES[1:]:
        assert not texts["dev"] & texts[held], held
    for path in DATA.rglob("*"):
        if path.is_file() and path.name not in ("dev.jsonl", "home.yaml"):
            assert "heldout" in path.name, f"{path}: a held-out file must say so in its name"


def test_generator_is_deterministic_and_matches_the_files(corpus: ModuleType) -> None:
    first = corpus.generate(corpus.SEED)
    again = corpus.generate(corpus.SEED)
    other = corpus.generate(corpus.SEED + 1)
    for split in corpus.SPLITS:
        assert first[split][:20] == again[split][:20]
        on_disk = (DATA / f"{split}.jsonl").read_text(encoding="utf-8").splitlines()
        assert [json.loads(x) for x in on_disk] == first[split], f"regenerate {split}.jsonl"
    assert [x["text"] for x in first["dev"][:20]] != [x["text"] for x in other["dev"][:20]]


def test_scorer_runs_on_a_sample_and_prints_every_role(
    tmp_path: Path, splits: dict[str, list[dict[str, Any]]], capsys: pytest.CaptureFixture[str]
) -> None:
    bench = _module("bench_language")
    sample = splits["dev"][:10] + splits["heldout_map"][:10] + splits["heldout_handwritten"][:10]
    (tmp_path / "dev.jsonl").write_text("".join(json.dumps(x) + "\n" for x in sample))
    out = tmp_path / "figures.json"
    assert bench.main(["--corpus", str(tmp_path), "--misses", "3", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    for role in bench.ROLES:
        assert any(row.startswith(role) for row in printed.splitlines()), role
    assert "latency median" in printed and "latency p95" in printed
    figures = json.loads(out.read_text())
    dev = figures["splits"]["dev"]
    assert dev["n"] == 30
    assert set(dev["accuracy"]) == set(bench.ROLES)
    assert all(a is None or 0.0 <= a <= 1.0 for a in dev["accuracy"].values())


def test_scorer_scores_roles() -> None:
    bench = _module("bench_language")
    gold = {
        "task": "guide",
        "vip": 2,
        "goal": "fridge",
        "via": [],
        "pickup": "drawer",
        "constraints": [{"kind": "safety_zone", "name": "box", "margin": 0.5}],
        "clarify": False,
        "clarify_reason": None,
        "candidates": [],
    }
    right = {
        "task": "guide",
        "vip": 2,
        "goal": {"name": "fridge"},
        "via": [],
        "constraints": [{"kind": "safety_zone", "name": "box", "margin": 0.53}],
        "clarify": None,
    }
    assert all(ok is not False for ok in bench.score_line(gold, right).values())
    wrong = {
        **right,
        "goal": {"name": "drawer"},
        "constraints": [{"kind": "safety_zone", "name": "box", "margin": 0.6}],
    }
    got = bench.score_line(gold, wrong)
    assert got["goal"] is False and got["pickup"] is False and got["margins"] is False
    assert got["constraints"] is True and got["fully_right"] is False
    asked = bench.score_line(
        {**gold, "clarify": True, "clarify_reason": "ambiguous"},
        {**right, "clarify": "Which chair?"},
    )
    assert asked["clarification"] is True and asked["fully_right"] is True
    assert bench.score_line(gold, {**right, "clarify": "Which?"})["clarification"] is False
