"""Stroke interpretation on synthetic hand-like strokes, and the ``lim2n sketch`` command."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from lim2n.cli import main
from lim2n.envs.constraints import constraints_from
from lim2n.envs.static_map import StaticMap
from lim2n.sketch import SketchConfig, SketchError, interpret, interpret_strokes

MAP = StaticMap.load("apartment")


def hand(points: np.ndarray, seed: int, jitter: float = 0.012) -> list[list[float]]:
    """A hand-drawn version of a polyline: uneven point spacing and pen jitter."""
    rng = np.random.default_rng(seed)
    pts = np.asarray(points, dtype=np.float64)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    # A mouse reports points unevenly: fast in the middle of a movement, dense at the ends.
    steps = rng.uniform(0.005, 0.12, size=int(s[-1] / 0.03) + 10)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    t = t[t < s[-1]]
    t = np.append(t, s[-1])
    xy = np.stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])], axis=1)
    xy[1:-1] += rng.normal(0.0, jitter, size=(len(xy) - 2, 2))
    return xy.round(4).tolist()


def arc(cx: float, cy: float, r: float, start: float, sweep: float, ry: float | None = None):
    a = start + np.linspace(0.0, sweep, max(8, int(abs(sweep) * 40)))
    return np.stack([cx + r * np.cos(a), cy + (ry or r) * np.sin(a)], axis=1)


def kinds(sketch: dict[str, Any]) -> list[str]:
    return [i.kind for i in interpret(sketch, MAP).items]


# -- closed patterns -----------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
def test_exactly_closed_loop_is_a_potential_obstacle(seed: int) -> None:
    stroke = hand(arc(5.5, 4.0, 0.5, 0.3, math.tau), seed)
    stroke.append(stroke[0])
    (item,) = interpret({"strokes": [stroke], "clicks": []}, MAP).items
    assert item.kind == "potential_obstacle"
    poly = item.constraint.polygon  # type: ignore[union-attr]
    assert poly.is_valid
    assert poly.area == pytest.approx(math.pi * 0.25, rel=0.1)
    assert poly.contains(Point(5.5, 4.0))
    assert len(poly.exterior.coords) < 40, "the outline is simplified, not every jitter point"


@pytest.mark.parametrize("seed", range(4))
def test_loop_with_a_small_gap_is_closed(seed: int) -> None:
    stroke = hand(arc(2.6, 4.2, 1.1, 0.0, math.tau * 330 / 360, ry=0.7), seed)
    (item,) = interpret({"strokes": [stroke], "clicks": []}, MAP).items
    assert item.kind == "potential_obstacle"
    assert item.constraint.polygon.contains(Point(2.6, 4.2))  # type: ignore[union-attr]


@pytest.mark.parametrize("seed", range(4))
def test_overshoot_that_crosses_the_start_is_cut_off(seed: int) -> None:
    # A rectangle around the carpet drawn one and a bit times round: the end runs 0.6 m
    # past the start and crosses the first side.
    rect = np.array([[1.7, 3.4], [3.6, 3.4], [3.6, 5.0], [1.6, 5.0], [1.6, 3.3], [2.3, 3.3]])
    stroke = hand(rect, seed)
    (item,) = interpret({"strokes": [stroke], "clicks": []}, MAP).items
    assert item.kind == "potential_obstacle"
    poly = item.constraint.polygon  # type: ignore[union-attr]
    truth = Polygon([[1.6, 3.4], [3.6, 3.4], [3.6, 5.0], [1.6, 5.0]])
    assert poly.intersection(truth).area / poly.union(truth).area > 0.9
    # Named after the map object it circles, as a user would expect.
    assert item.name == "carpet"


def test_lead_in_and_overshoot_without_a_crossing_are_trimmed() -> None:
    # The pen starts a little outside the loop and ends just inside the start: no crossing.
    pts = np.concatenate([[[5.2, 3.2]], arc(5.5, 4.0, 0.6, -math.pi / 2, math.tau * 0.97)])
    (item,) = interpret({"strokes": [hand(pts, 3)], "clicks": []}, MAP).items
    assert item.kind == "potential_obstacle"
    assert item.constraint.polygon.contains(Point(5.5, 4.0))  # type: ignore[union-attr]


def test_benchmark_test_6_puddle_loop() -> None:
    from lim2n.envs.scenarios import Scenario

    test = Scenario.load("static").test(6)
    result = interpret(test.sketch, MAP)
    (obstacle,) = result.constraints
    assert obstacle.kind == "potential_obstacle"
    assert obstacle.name == "sketch_1"
    (expected,) = [c for c in test.expected_constraints if c.name == "sketch_1"]
    iou = (
        obstacle.polygon.intersection(expected.polygon).area
        / obstacle.polygon.union(expected.polygon).area
    )
    assert iou > 0.9


# -- near-misses: open strokes ------------------------------------------------------------
@pytest.mark.parametrize("sweep_deg", [180, 270, 300])
def test_arc_that_is_not_closed_is_a_route(sweep_deg: int) -> None:
    stroke = hand(arc(5.0, 4.0, 1.0, 0.0, math.radians(sweep_deg)), sweep_deg)
    (item,) = interpret({"strokes": [stroke], "clicks": []}, MAP).items
    assert item.kind == "route"


def test_line_drawn_there_and_back_is_a_route_not_a_loop() -> None:
    pts = np.array([[2.0, 2.0], [6.0, 2.05], [2.1, 2.1]])
    assert kinds({"strokes": [hand(pts, 1)], "clicks": []}) == ["route"]


def test_route_with_a_loop_in_the_middle_stays_a_route() -> None:
    # Going round something in the middle of a long trace crosses itself, but the long
    # lead-in and run-out say it is a route.
    pts = np.concatenate(
        [[[1.0, 2.0]], arc(4.5, 2.6, 0.6, -math.pi / 2, math.tau + 0.3), [[8.5, 2.5]]]
    )
    assert kinds({"strokes": [hand(pts, 2)], "clicks": []}) == ["route"]


@pytest.mark.parametrize("seed", range(3))
def test_route_waypoints_follow_the_trace_in_drawing_order(seed: int) -> None:
    corner = np.array([[4.5, 2.5], [4.5, 5.0], [8.0, 5.0]])
    (item,) = interpret({"strokes": [hand(corner, seed)], "clicks": []}, MAP).items
    assert item.kind == "route"
    wp = np.array(item.waypoints)
    assert np.allclose(wp[0], corner[0], atol=0.05) and np.allclose(wp[-1], corner[-1], atol=0.05)
    # Near the corner, every waypoint close to the drawn path, and not too many of them.
    assert np.min(np.hypot(*(wp - corner[1]).T)) < 0.2
    line = Polygon([*corner, corner[-1] + [0, 0.001]]).exterior
    assert all(line.distance(Point(*p)) < 0.15 for p in wp)
    gaps = np.hypot(*np.diff(wp, axis=0).T)
    assert gaps.max() <= SketchConfig().waypoint_max_spacing + 1e-9
    assert 4 <= len(wp) <= 10
    # Drawing order: the reversed trace gives the reversed route.
    rev = interpret({"strokes": [hand(corner[::-1], seed)], "clicks": []}, MAP).items[0]
    assert np.allclose(rev.waypoints[0], corner[-1], atol=0.05)


# -- outline with extension lines: safety zones ------------------------------------------
def cabinet_outline(seed: int) -> list[list[float]]:
    rect = np.array([[9.45, 1.95], [9.98, 1.95], [9.98, 3.25], [9.45, 3.25], [9.45, 1.95]])
    return hand(rect, seed, jitter=0.008)


@pytest.mark.parametrize("seed", range(3))
def test_outline_with_one_outward_line_is_a_safety_zone(seed: int) -> None:
    ext = hand(np.array([[9.47, 2.6], [8.97, 2.62]]), seed + 10, jitter=0.005)
    result = interpret({"strokes": [cabinet_outline(seed), ext], "clicks": []}, MAP)
    (item,) = result.items
    assert item.kind == "safety_zone"
    assert item.strokes == (0, 1)
    assert item.name == "glass_cabinet"
    zone = item.constraint
    assert zone is not None and zone.kind == "safety_zone"
    assert zone.margin == pytest.approx(0.5, abs=0.03)
    d = item.to_dict()
    assert set(d) == {"kind", "name", "margin", "polygon"}
    # The item is what env.reset takes.
    assert constraints_from([d])[0].kind == "safety_zone"


def test_several_extension_lines_give_their_mean_length_and_order_does_not_matter() -> None:
    left = [[9.45, 2.6], [8.95, 2.6]]
    down = [[9.7, 1.95], [9.7, 1.35]]
    result = interpret({"strokes": [left, cabinet_outline(0), down], "clicks": []}, MAP)
    (item,) = result.items
    assert item.kind == "safety_zone"
    assert item.strokes == (1, 0, 2)
    assert item.constraint.margin == pytest.approx(0.55, abs=0.02)  # type: ignore[union-attr]


def test_short_line_pointing_inward_or_far_away_is_not_an_extension() -> None:
    inward = [[8.9, 2.6], [9.45, 2.6]]  # ends on the outline: drawn toward it
    far = [[7.0, 1.0], [7.5, 1.0]]
    result = interpret({"strokes": [cabinet_outline(1), inward, far], "clicks": []}, MAP)
    assert [i.kind for i in result.items] == ["potential_obstacle", "route", "route"]


def test_long_line_from_an_outline_is_a_route() -> None:
    long = [[9.45, 2.6], [6.0, 2.6]]
    result = interpret({"strokes": [cabinet_outline(2), long], "clicks": []}, MAP)
    assert [i.kind for i in result.items] == ["potential_obstacle", "route"]


# -- clicks, the result, degenerate input --------------------------------------------------
@pytest.mark.parametrize(
    ("sketch", "needle", "stroke"),
    [
        ({"strokes": [[[1, 1], [2, 2]], [[3.0, 3.0]]]}, "stroke 1 (strokes[1]): has 1 point", 1),
        ({"strokes": [[]]}, "stroke 0 (strokes[0]): has 0 points", 0),
        ({"strokes": [[[2, 2], [2, 2], [2, 2]]]}, "stroke 0 (strokes[0]): has length 0.000", 0),
        (
            {"strokes": [[[1, 1], [float("nan"), 2]]]},
            "stroke 0, point 1 (strokes[0][1]): coordinates must be finite",
            0,
        ),
        (
            {"strokes": [[[1, 1], [2, float("inf")]]]},
            "stroke 0, point 1 (strokes[0][1]): coordinates must be finite",
            0,
        ),
        (
            {"strokes": [[[1, 1], [2, 2]], [[1, 1], [12, 2]]]},
            "stroke 1, point 1 (strokes[1][1]): point (12, 2) lies outside",
            1,
        ),
        ({"strokes": [[[1, 1], [-3, 2]]]}, "lies outside map 'apartment'", 0),
        (
            {"strokes": [[[1, 1], [2, "x"]]]},
            "stroke 0, point 1 (strokes[0][1]): expected [x, y]",
            0,
        ),
        (
            {"strokes": [[[1, 1], [2, True]]]},
            "stroke 0, point 1 (strokes[0][1]): expected [x, y]",
            0,
        ),
        ({"strokes": ["abc"]}, "stroke 0 (strokes[0]): expected a list", 0),
    ],
)
def test_degenerate_strokes_are_refused_naming_the_stroke(
    sketch: dict[str, Any], needle: str, stroke: int
) -> None:
    with pytest.raises(SketchError, match=None) as err:
        interpret(sketch, MAP)
    assert needle in str(err.value)
    assert err.value.stroke == stroke


@pytest.mark.parametrize(
    ("sketch", "needle"),
    [
        ({"clicks": [[1.0]]}, "click 0 (clicks[0]): expected [x, y]"),
        ({"clicks": [[1, 1], [float("nan"), 1]]}, "click 1 (clicks[1]): coordinates must be"),
        ({"clicks": [[11.0, 1.0]]}, "click 0 (clicks[0]): point (11, 1) lies outside"),
        ({"strokes": {}}, "'strokes' must be a list"),
        ({"strokes": [], "lines": []}, "unknown key 'lines'"),
        ([], "sketch JSON must be an object"),
    ],
)
def test_bad_clicks_and_shapes_are_refused(sketch: Any, needle: str) -> None:
    with pytest.raises(SketchError) as err:
        interpret(sketch, MAP)
    assert needle in str(err.value)


def test_config_rejects_nonsense() -> None:
    with pytest.raises(ValueError, match="close_gap_fraction"):
        SketchConfig(close_gap_fraction=1.5)
    with pytest.raises(ValueError, match="spacing"):
        SketchConfig(spacing=0)


def test_thresholds_come_from_the_config() -> None:
    gap = hand(arc(5.5, 4.0, 0.5, 0.0, math.tau * 330 / 360), 0)
    assert interpret_strokes([gap], [], MAP).items[0].kind == "potential_obstacle"
    strict = SketchConfig(close_gap_fraction=0.02)
    assert interpret_strokes([gap], [], MAP, strict).items[0].kind == "route"


# -- the CLI contract ----------------------------------------------------------------------
def write(tmp_path: Path, data: Any) -> str:
    path = tmp_path / "strokes.json"
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return str(path)


def test_cli_prints_items_per_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    loop = hand(arc(5.5, 4.0, 0.5, 0.0, math.tau), 0)
    loop.append(loop[0])
    sketch = {
        "strokes": [loop, [[4.5, 2.5], [4.5, 5.0]], cabinet_outline(0), [[9.45, 2.6], [8.95, 2.6]]],
        "clicks": [[9.0, 6.4]],
    }
    map_yaml = str(Path(MAP.source))
    assert main(["sketch", "--map", map_yaml, "--json", write(tmp_path, sketch)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [i["kind"] for i in out["items"]] == [
        "potential_obstacle",
        "route",
        "safety_zone",
        "goal",
    ]
    po, route, zone, goal = out["items"]
    assert len(po["polygon"]) >= 3 and all(len(p) == 2 for p in po["polygon"])
    assert route["waypoints"][0] == [4.5, 2.5] and route["waypoints"][-1] == [4.5, 5.0]
    assert zone["margin"] == pytest.approx(0.5, abs=0.02) and len(zone["polygon"]) >= 3
    assert goal["xy"] == [9.0, 6.4]


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ({"strokes": [[[1, 1], [2, 2]], [[3, 3]]], "clicks": []}, "stroke 1 (strokes[1])"),
        ('{"strokes": [[[1, 1], [NaN, 2]]]}', "(strokes[0][1]): coordinates must be finite"),
        ("{not json", "not valid JSON"),
    ],
)
def test_cli_bad_input_exits_non_zero_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: Any, needle: str
) -> None:
    code = main(["sketch", "--map", "apartment", "--json", write(tmp_path, content)])
    captured = capsys.readouterr()
    assert code != 0
    assert captured.out == ""
    err = captured.err.strip()
    assert "\n" not in err and needle in err and err.startswith("lim2n sketch: error:")


def test_cli_missing_files_are_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sketch", "--map", "apartment", "--json", str(tmp_path / "no.json")]) != 0
    assert "no.json" in capsys.readouterr().err
    assert main(["sketch", "--map", str(tmp_path / "no.yaml"), "--json", "x"]) != 0
    assert "no.yaml" in capsys.readouterr().err


def test_interpret_strokes_gives_the_items() -> None:
    items = interpret_strokes([[[4.5, 2.5], [4.5, 4.5]]], [[9.0, 6.4]], MAP).items
    assert [i.kind for i in items] == ["route", "goal"]
    assert items[1].xy == (9.0, 6.4)


# -- bad input at the door (issue 17) --------------------------------------------------------
def test_cli_reads_stdin_with_the_guarded_reader(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO('{"clicks": [[9.0, 6.4]]}'))
    assert main(["sketch", "--map", "apartment", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["items"][0]["xy"] == [9.0, 6.4]
    deep = "[" * 100 + "]" * 100
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(deep.encode())))
    assert main(["sketch", "--map", "apartment", "--json", "-"]) != 0
    assert "-: nested more than 64 levels deep" in capsys.readouterr().err
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(b'{"clicks": []}\xff')))
    assert main(["sketch", "--map", "apartment", "--json", "-"]) != 0
    assert "-: stdin is not UTF-8 text" in capsys.readouterr().err


def test_sketch_config_ranges_are_checked_with_their_keys() -> None:
    from lim2n.config import ConfigError, from_dict
    from lim2n.errors import InputError

    with pytest.raises(ConfigError, match=r"SketchConfig.time_budget: nan is not a finite"):
        SketchConfig(time_budget=float("nan"))
    with pytest.raises(InputError, match="max_points"):
        from_dict(SketchConfig, {"max_points": 1})
    with pytest.raises(InputError, match="waypoint_min_spacing < waypoint_max_spacing"):
        SketchConfig(waypoint_min_spacing=2.0)
    assert issubclass(SketchError, InputError)
