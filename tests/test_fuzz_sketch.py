"""Sketches at the door: every stroke and click read into sound geometry, or refused by name.

The property tests draw sketches — random walks, loops going round once or several times,
figure-8s, scribbles, strokes of up to a thousand points, and bad points among them (NaN,
inf, huge integers, bools, strings, points off the map) — and check that each is either
read into items whose polygons are valid, enclose at least ``min_area`` and have finite
corners on the map, or refused with a :class:`~lim2n.errors.InputError` whose message names
the stroke, the click or the sketch; and that none takes more than the sketch's CPU budget.
The regression tests are the sketches the fuzzing of issue 17 found.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lim2n.envs.static_map import StaticMap
from lim2n.errors import InputError
from lim2n.plan import Plan, PlanError, make_plan
from lim2n.sketch import SketchConfig, SketchError, SketchResult, interpret, interpret_strokes

MAP = StaticMap.load("apartment")
X0, Y0, X1, Y1 = MAP.bounds
CFG = SketchConfig()
BAD: list[Any] = [float("nan"), float("inf"), -float("inf"), 10**400, 2**64, 1e308, -1e308]
BAD += [True, False, None, "1", [1.0], {}, 99.0, -50.0]
"""Coordinates no point may have (the last two lie off the map)."""


# -- the strokes ----------------------------------------------------------------------------
def walk(seed: int, n: int, step: float) -> list[list[float]]:
    """A random walk on the map (it crosses itself often when long)."""
    rng = np.random.default_rng(seed)
    centre = np.array([(X0 + X1) / 2, (Y0 + Y1) / 2])
    xy = np.cumsum(rng.normal(0.0, step, size=(n, 2)), axis=0) + centre
    return np.clip(xy, [X0, Y0], [X1, Y1]).round(4).tolist()


def loop(seed: int, n: int, r: float, turns: float, noise: float) -> list[list[float]]:
    """A loop round a random centre, going round ``turns`` times, with hand jitter."""
    rng = np.random.default_rng(seed)
    c = rng.uniform([X0 + r, Y0 + r], [X1 - r, Y1 - r]) if r < 3.5 else [5.0, 4.0]
    a = np.linspace(0.0, turns * math.tau, n) + rng.uniform(0, math.tau)
    rr = r * (1 + rng.normal(0.0, noise, size=n))
    xy = np.stack([c[0] + rr * np.cos(a), c[1] + rr * np.sin(a) * rng.uniform(0.4, 1.0)], 1)
    return np.clip(xy, [X0, Y0], [X1, Y1]).round(4).tolist()


def figure8(n: int, a: float, phase: float, extra: float) -> list[list[float]]:
    """A lemniscate of half-width ``a`` m started at ``phase``, overshooting by ``extra``."""
    t = np.linspace(0.0, math.tau + extra, n) + phase
    xy = np.stack([5.0 + a * np.sin(t), 4.0 + 0.8 * a * np.sin(t) * np.cos(t)], 1)
    return xy.round(4).tolist()


def scribble(seed: int, n: int, closed: bool) -> list[list[float]]:
    """Points thrown anywhere on the map: a stroke that crosses itself ~n²/10 times."""
    rng = np.random.default_rng(seed)
    xy = np.stack([rng.uniform(X0, X1, n), rng.uniform(Y0, Y1, n)], 1)
    if closed:
        xy[-1] = xy[0]
    return xy.round(3).tolist()


seeds = st.integers(0, 2**32 - 1)
strokes = st.one_of(
    st.builds(walk, seeds, st.integers(2, 1000), st.floats(0.005, 0.5)),
    st.builds(
        loop, seeds, st.integers(8, 1000), st.floats(0.05, 4.0), st.floats(0.7, 3.2),
        st.floats(0.0, 0.2),
    ),
    st.builds(figure8, st.integers(20, 600), st.floats(0.1, 3.0), st.floats(0, 7), st.floats(0, 1)),
    st.builds(scribble, seeds, st.integers(3, 1000), st.booleans()),
    st.lists(st.lists(st.floats(-1.0, 11.0), min_size=2, max_size=2), max_size=30),
)  # fmt: skip


@st.composite
def spoiled(draw: st.DrawFn, stroke: st.SearchStrategy[list[list[float]]]) -> list[Any]:
    """A stroke, sometimes with one point (or one coordinate) replaced by junk."""
    pts: list[Any] = draw(stroke)
    if pts and draw(st.integers(0, 3)) == 0:
        k = draw(st.integers(0, len(pts) - 1))
        bad = draw(st.sampled_from(BAD))
        pts[k] = draw(st.sampled_from([[bad, pts[k][1]], [pts[k][0], bad], bad, [bad]]))
    return pts


clicks = st.lists(
    st.one_of(
        st.lists(st.floats(X0, X1), min_size=2, max_size=2),
        st.lists(st.sampled_from(BAD), min_size=2, max_size=2),
        st.sampled_from(BAD),
    ),
    max_size=3,
)


def assert_sound(result: SketchResult, cfg: SketchConfig = CFG) -> None:
    """Every polygon valid, big enough and on the map; every point finite and on the map."""
    tol = cfg.bounds_tolerance + 1e-9
    for c in result.constraints:
        poly = c.polygon if c.kind == "potential_obstacle" else c.footprint  # type: ignore[union-attr]
        assert poly.is_valid and poly.area >= cfg.min_area, (c.name, poly.area)
        xy = np.asarray(poly.exterior.coords)
        assert np.isfinite(xy).all()
        assert (xy >= [X0 - tol, Y0 - tol]).all() and (xy <= [X1 + tol, Y1 + tol]).all()
        if c.kind == "safety_zone":
            assert 0 < c.margin <= cfg.extension_max_length  # type: ignore[union-attr]
    for item in result.items:
        for x, y in (*item.waypoints, *([item.xy] if item.xy else [])):
            assert math.isfinite(x) and math.isfinite(y)
            assert X0 - tol <= x <= X1 + tol and Y0 - tol <= y <= Y1 + tol


def assert_named(exc: InputError) -> None:
    """A refusal names what it refused and is not about the CPU budget."""
    msg = str(exc)
    assert msg and ("stroke" in msg or "click" in msg or "sketch" in msg), msg
    assert "too long to read" not in msg, msg


@given(st.lists(spoiled(strokes), max_size=4), clicks)
def test_random_sketches_are_read_soundly_or_refused_by_name(
    sketch: list[Any], taps: list[Any]
) -> None:
    try:
        result = interpret_strokes(sketch, taps, MAP)
    except InputError as exc:
        assert isinstance(exc, SketchError)
        assert_named(exc)
        return
    assert_sound(result)
    assert len(result.items) == len(taps) + len(sketch) - sum(
        len(i.strokes) - 1 for i in result.items if i.kind == "safety_zone"
    )


@given(strokes)
def test_one_stroke_is_read_well_within_the_budget(stroke: list[list[float]]) -> None:
    # A quarter of the default budget: no stroke the UI can send comes near it.
    cfg = SketchConfig(time_budget=CFG.time_budget / 4)
    try:
        result = interpret_strokes([stroke], [], MAP, cfg)
    except SketchError as exc:
        assert_named(exc)
        return
    assert_sound(result, cfg)


@given(
    st.sampled_from(["", "avoid the carpet", "go to the sofa", "keep 30 cm from the box"]),
    st.lists(spoiled(strokes), max_size=2),
    clicks,
)
def test_make_plan_with_random_strokes_gives_a_sound_plan_or_an_input_error(
    text: str, sketch: list[Any], taps: list[Any]
) -> None:
    try:
        plan = make_plan(text, MAP, sketch, taps)
    except InputError as exc:
        assert str(exc)
        return
    assert isinstance(plan, Plan)
    for c in plan.constraints:
        region = c.region
        assert region.is_valid and region.area > 0
        assert np.isfinite(np.asarray(region.exterior.coords)).all()
    points = [v.xy for v in plan.via] + ([plan.goal] if plan.goal else [])
    assert all(math.isfinite(x) and math.isfinite(y) for x, y in points)
    if plan.clarify is None:
        plan.mission()  # runs


# -- regressions: what the fuzzing of issue 17 found -----------------------------------------
@pytest.mark.parametrize("phase", [0.0, 0.3, math.pi / 2, 2.0, math.pi])
@pytest.mark.parametrize("extra", [0.0, 0.4])
@pytest.mark.parametrize("size", [0.3, 1.0, 1.5])
def test_figure_8_is_refused_not_read_as_one_lobe_or_a_sliver(
    phase: float, extra: float, size: float
) -> None:
    with pytest.raises(SketchError, match=r"stroke 0 \(strokes\[0\]\): .*figure-8") as err:
        interpret({"strokes": [figure8(160, size, phase, extra)]}, MAP)
    assert err.value.stroke == 0
    assert "draw each area as a loop of its own" in str(err.value)


def test_figure_8_next_to_a_good_loop_names_the_figure_8() -> None:
    good = loop(1, 120, 0.5, 1.0, 0.0)
    good.append(good[0])
    with pytest.raises(SketchError) as err:
        interpret({"strokes": [good, figure8(160, 1.0, 0.0, 0.0)]}, MAP)
    assert err.value.stroke == 1


def test_loop_with_a_small_twist_keeps_its_main_area() -> None:
    # Round once and a little more, the end curling back inside: one area, not a figure-8.
    pts = loop(2, 200, 1.0, 1.08, 0.0)
    (item,) = interpret({"strokes": [pts]}, MAP).items
    assert item.kind == "potential_obstacle"
    assert item.constraint.polygon.area > 1.0  # type: ignore[union-attr]


@pytest.mark.parametrize("turns", [1.3, 1.6, 2.0, 2.5])
@pytest.mark.parametrize("seed", range(3))
def test_loop_drawn_round_more_than_once_is_no_figure_8(turns: float, seed: int) -> None:
    # Its areas all wind the same way round; a figure-8's lobes wind opposite ways. (Round
    # twice or more, the middle is wound round an even number of times, which the repair
    # of the outline leaves out: the rest is too thin for a loop, and it is read as a
    # route, as it always was.)
    (item,) = interpret({"strokes": [loop(seed, 300, 1.0, turns, 0.05)]}, MAP).items
    if turns < 2:
        assert item.kind == "potential_obstacle"
        assert item.constraint.polygon.area > 1.0  # type: ignore[union-attr]


def test_341_point_self_crossing_stroke_is_read_well_within_the_budget() -> None:
    # It took 65 s of CPU in shapely.make_valid; now a tenth of the budget is plenty.
    stroke = scribble(0, 341, closed=True)
    result = interpret_strokes([stroke], [], MAP, SketchConfig(time_budget=0.2))
    assert [i.kind for i in result.items] == ["route"]  # a scribble is no loop
    assert_sound(result)


def test_scribbles_of_the_largest_size_stay_within_the_budget() -> None:
    sketch = [scribble(k, 4000, closed=True) for k in range(8)]
    interpret_strokes(sketch, [], MAP, SketchConfig(time_budget=1.0))


def test_the_cpu_budget_refuses_a_sketch_that_takes_too_long() -> None:
    cfg = SketchConfig(time_budget=1e-9)
    with pytest.raises(SketchError, match=r"takes too long to read.*draw fewer or simpler"):
        interpret_strokes([walk(0, 500, 0.05)], [], MAP, cfg)


@pytest.mark.parametrize("huge", [10**400, -(10**400), 2**1024])
def test_huge_integer_in_a_click_is_refused_naming_the_click(huge: int) -> None:
    with pytest.raises(SketchError, match=r"click 1 \(clicks\[1\]\): expected \[x, y\]") as e:
        interpret({"clicks": [[1.0, 1.0], [huge, 2.0]]}, MAP)
    assert e.value.click == 1
    assert "digits" in str(e.value) and len(str(e.value)) < 200


def test_huge_integer_in_a_stroke_is_refused_naming_the_point() -> None:
    with pytest.raises(SketchError, match=r"strokes\[0\]\[1\]\): expected \[x, y\]") as e:
        interpret({"strokes": [[[1, 1], [2, 10**5000]]]}, MAP)
    assert e.value.stroke == 0 and len(str(e.value)) < 200


@pytest.mark.parametrize(
    ("sketch", "needle"),
    [
        ({"strokes": [[[1.0, 1.0]] * 4001]}, "stroke 0 (strokes[0]): has 4001 points"),
        ({"strokes": [[[1, 1], [2, 2]]] * 65}, "65 strokes, more than the 64"),
        ({"clicks": [[1, 1]] * 65}, "65 clicks, more than the 64"),
        ({"strokes": [[[1, 1], [2, None]]]}, "(strokes[0][1]): expected [x, y]"),
        ({10: []}, "unknown key 10"),
    ],
)
def test_caps_and_junk_are_refused_by_name(sketch: dict[Any, Any], needle: str) -> None:
    with pytest.raises(SketchError) as err:
        interpret(sketch, MAP)
    assert needle in str(err.value)


def test_strokes_and_clicks_that_are_no_lists_are_refused() -> None:
    with pytest.raises(SketchError, match="'strokes' must be a list"):
        interpret_strokes("abc", [], MAP)  # type: ignore[arg-type]
    with pytest.raises(SketchError, match="'clicks' must be a list"):
        make_plan("go to the sofa", MAP, [], 5)  # type: ignore[arg-type]


def test_errors_are_input_errors() -> None:
    assert issubclass(SketchError, InputError) and issubclass(PlanError, InputError)
