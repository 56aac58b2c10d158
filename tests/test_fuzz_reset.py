"""Reset options fuzzed: every option dict is either a sound episode or an OptionError naming
the option; and the cases the issue found, one test each."""

from __future__ import annotations

import math
import re
from functools import cache
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lim2n.envs import NavEnv, ResetError
from lim2n.envs.constraints import ConstraintError, Mission, constraint_from_dict, polygon_from
from lim2n.errors import InputError, OptionError

KEYS = [
    "start",
    "goal",
    "mission",
    "constraints",
    "hazards",
    "checkpoints",
    "randomize_obstacles",
    "obstacles",
    "pedestrians",
]

# Free spots of the apartment (10 x 8 m), far from the furniture.
FREE = [(1.5, 3.0), (4.0, 4.0), (5.5, 2.5), (8.0, 1.5), (3.5, 5.5)]


@cache
def env() -> NavEnv:
    # One env for all examples (hypothesis re-runs the test body, not the fixture).
    return NavEnv({"pedestrians": {"count": 2}})


junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**40), max_value=10**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=4),
    st.sampled_from([10**400, "1", "false", b"\x00", 1j, (), {}]),
)
number = st.one_of(
    st.floats(min_value=-2.0, max_value=12.0),
    st.integers(min_value=-1, max_value=11),
    st.sampled_from([math.nan, math.inf, -math.inf, 500.0, 1e300, True, False, "3"]),
)
free_point = st.sampled_from(FREE).map(list)
# Mostly sound points, so that the deeper checks are reached too.
point = st.one_of(
    free_point,
    free_point,
    free_point,
    st.lists(number, min_size=0, max_size=4),
    st.tuples(number, number),
    junk,
)
rectangle = st.builds(
    lambda x, y, w, h: [[x, y], [x + w, y], [x + w, y + h], [x, y + h]],
    st.floats(-1, 10),
    st.floats(-1, 8),
    st.floats(0, 2),
    st.floats(0, 2),
)
# Rectangles twice: mostly sound polygons, so that the deeper checks are reached too.
polygon = st.one_of(st.lists(point, min_size=0, max_size=5), rectangle, rectangle, junk)
constraint = st.one_of(
    st.fixed_dictionaries(
        {"kind": st.sampled_from(["potential_obstacle", "safety_zone"]), "polygon": polygon},
        optional={"name": st.text(max_size=4), "margin": st.floats(0, 1)},
    ),
    st.fixed_dictionaries(
        {"kind": st.sampled_from(["potential_obstacle", "safety_zone", "carpet"])},
        optional={
            "polygon": polygon,
            "name": st.one_of(st.text(max_size=4), junk),
            "margin": st.one_of(st.floats(-1, 6), junk),
            "junk": junk,
        },
    ),
    junk,
)
via = st.one_of(
    point,
    st.fixed_dictionaries(
        {"xy": point}, optional={"name": st.one_of(st.text(max_size=3), junk), "radius": number}
    ),
)
mission = st.one_of(
    st.fixed_dictionaries(
        {"task": st.just("goto"), "goal": free_point},
        optional={"via": st.lists(via, max_size=2)},
    ),
    st.fixed_dictionaries(
        {"task": st.sampled_from(["goto", "follow", "guide", "dance"])},
        optional={
            "goal": st.one_of(point, st.fixed_dictionaries({"xy": point})),
            "via": st.one_of(st.lists(via, max_size=3), junk),
            "vip": st.one_of(st.integers(0, 5), junk),
            "clarify": junk,
        },
    ),
    st.builds(lambda xy: Mission("goto", goal=xy), st.sampled_from(FREE)),
    junk,
)
pedestrian = st.one_of(
    st.fixed_dictionaries(
        {"id": st.integers(5, 12), "position": free_point},
        optional={"route": st.lists(free_point, max_size=2), "policy": st.just("orca")},
    ),
    st.fixed_dictionaries(
        {"id": st.one_of(st.integers(0, 12), junk), "position": point},
        optional={
            "route": st.one_of(st.lists(point, max_size=3), junk),
            "policy": st.sampled_from(["sfm", "orca", "walk"]),
            "speed": st.one_of(st.floats(-1, 6), junk),
            "loop": junk,
            "name": junk,
        },
    ),
    junk,
)
VALUES: dict[str, st.SearchStrategy[Any]] = {
    "start": st.one_of(
        st.builds(lambda xy, t: [*xy, t], st.sampled_from(FREE), number),
        st.lists(number, max_size=4),
        point,
    ),
    "goal": point,
    "mission": mission,
    "constraints": st.one_of(st.lists(constraint, max_size=3), junk),
    "hazards": st.one_of(st.lists(constraint, max_size=2), junk),
    "checkpoints": st.one_of(st.lists(via, max_size=3), junk),
    "randomize_obstacles": st.one_of(st.booleans(), st.booleans(), junk),
    "obstacles": st.one_of(st.lists(polygon, max_size=2), junk),
    "pedestrians": st.one_of(st.lists(pedestrian, max_size=3), junk),
}


@st.composite
def option_dicts(draw: st.DrawFn) -> dict[Any, Any]:
    """Options of every shape: real keys and junk ones, junk values among sound ones."""
    keys = draw(st.lists(st.sampled_from([*KEYS, "gaol", "Start", ""]), max_size=4, unique=True))
    return {k: draw(VALUES.get(k, junk)) for k in keys}


# Sound-looking options: points near or on the map, real polygons, real people. Some are
# off the map, inside furniture or on top of each other; most make an episode.
coordinate = st.floats(min_value=-1.0, max_value=11.0)
near_point = st.one_of(free_point, st.tuples(coordinate, coordinate).map(list))
box = st.builds(
    lambda x, y, w, h: [[x, y], [x + w, y], [x + w, y + h], [x, y + h]],
    st.floats(0, 9),
    st.floats(0, 7),
    st.floats(0.05, 1.5),
    st.floats(0.05, 1.5),
)
SOUND: dict[str, st.SearchStrategy[Any]] = {
    "start": st.builds(lambda xy, t: [*xy, t], st.sampled_from(FREE), st.floats(-4, 4)),
    "goal": near_point,
    "mission": st.fixed_dictionaries(
        {"task": st.just("goto"), "goal": free_point},
        optional={"via": st.lists(near_point, max_size=2)},
    ),
    "constraints": st.lists(
        st.fixed_dictionaries(
            {"kind": st.sampled_from(["potential_obstacle", "safety_zone"]), "polygon": box},
            optional={"margin": st.floats(0, 0.5)},
        ),
        max_size=2,
    ),
    "checkpoints": st.lists(near_point, max_size=2),
    "randomize_obstacles": st.booleans(),
    "obstacles": st.lists(box, max_size=2),
    "pedestrians": st.lists(
        st.fixed_dictionaries(
            {"id": st.integers(5, 9), "position": near_point},
            optional={"route": st.lists(free_point, max_size=2), "policy": st.just("orca")},
        ),
        max_size=2,
    ),
}


@st.composite
def sound_option_dicts(draw: st.DrawFn) -> dict[str, Any]:
    keys = draw(st.lists(st.sampled_from(sorted(SOUND)), max_size=4, unique=True))
    return {k: draw(SOUND[k]) for k in keys}


def names_an_option(message: str, options: dict[Any, Any]) -> bool:
    """Whether an error message names one of the options given (or calls a key unknown)."""
    if message.startswith("unknown reset option"):
        return True
    return any(re.search(rf"reset option {re.escape(str(k))}\b", message) for k in options)


def finite(obs: Any) -> bool:
    parts = obs.values() if isinstance(obs, dict) else [obs]
    return all(np.all(np.isfinite(np.asarray(p, dtype=np.float64))) for p in parts)


def check_reset(options: dict[Any, Any]) -> None:
    """Reset with ``options``: a sound episode (finite observation, and a step with a finite
    reward), or an OptionError that names the option."""
    e = env()
    try:
        obs, info = e.reset(seed=0, options=options)
    except InputError as exc:
        assert isinstance(exc, OptionError), repr(exc)
        assert names_an_option(str(exc), options), str(exc)
        assert len(str(exc)) < 800, "a message is a readable line, not a dump of the input"
        return
    except ResetError as exc:
        # Sound options the map cannot fit (a constraint over the whole floor): not bad input.
        assert "could not place" in str(exc)
        return
    assert finite(obs)
    assert all(math.isfinite(v) for v in info["pose"])
    obs, reward, _, _, info = e.step(np.array([0.5, 0.2], dtype=np.float32))
    assert math.isfinite(reward) and finite(obs)
    assert all(math.isfinite(v) for v in info["reward_terms"].values())


@given(options=option_dicts())
def test_reset_takes_any_options_or_names_the_bad_one(options: dict[Any, Any]) -> None:
    check_reset(options)


@given(options=sound_option_dicts())
def test_reset_takes_sound_looking_options_or_names_the_bad_one(options: dict[str, Any]) -> None:
    check_reset(options)


keys = st.one_of(st.none(), st.booleans(), st.integers(), st.text(max_size=4))


@given(options=st.one_of(junk, st.lists(junk, max_size=2), st.dictionaries(keys, junk, max_size=2)))
def test_options_that_are_no_mapping_of_names_are_refused(options: Any) -> None:
    if options is None or options == {} or options == ():
        return  # no options at all
    with pytest.raises(OptionError, match="reset option"):
        env().reset(seed=0, options=options)


# -- the cases the issue found ---------------------------------------------------------------


def refused(options: dict[str, Any], match: str) -> OptionError:
    with pytest.raises(OptionError, match=match) as caught:
        env().reset(seed=0, options=options)
    return caught.value


def test_a_via_point_off_the_map_is_refused_not_made_the_target() -> None:
    far = {"task": "goto", "goal": {"xy": [2.0, 2.0]}, "via": [{"xy": [500.0, 2.0]}]}
    err = refused({"mission": far}, r"reset option mission: via\[0\]: \(500, 2\) lies outside")
    assert "'apartment' (0..10 x 0..8 m)" in str(err)
    refused({"checkpoints": [[500.0, 2.0]]}, r"reset option checkpoints\[0\]: .* outside")
    refused({"goal": [500.0, 2.0]}, r"reset option goal: \(500, 2\) lies outside")


def test_randomize_obstacles_must_be_true_or_false() -> None:
    refused({"randomize_obstacles": "false"}, r"randomize_obstacles: expected true or false")
    refused({"randomize_obstacles": 0}, "randomize_obstacles: expected true or false")
    env().reset(seed=0, options={"randomize_obstacles": False})
    layout = env().world.layout
    assert not layout.random_squares and not len(layout.random_segments)


def test_a_huge_pedestrian_id_is_refused() -> None:
    peds = [{"id": 10**30, "position": [2.0, 2.0]}]
    refused({"pedestrians": peds}, r"pedestrians\[0\]\.id: expected an id in 0\.\.2147483647")
    refused({"mission": {"task": "follow", "vip": 10**30}}, r"mission\.vip: expected an integer")
    refused({"mission": {"task": "follow", "vip": 77}}, "mission: mission names VIP 77")


def test_a_start_that_is_no_pose_is_refused() -> None:
    refused({"start": True}, r"reset option start: expected \[x, y, theta\]")
    refused({"start": [True, 2.0, 0.0]}, "start: .*True is not a number")
    refused({"start": ["1", "2", "0"]}, "start: .*'1' is not a number")
    refused({"start": [1.0, 2.0, 0.0, 4.0]}, r"start: expected \[x, y, theta\]")
    refused({"start": [1.0, float("nan"), 0.0]}, "start: .*coordinates must be finite")


def test_a_start_of_two_numbers_gets_a_heading() -> None:
    _, info = env().reset(seed=0, options={"start": [1.5, 3.0]})
    assert info["pose"][:2] == [1.5, 3.0] and math.isfinite(info["pose"][2])


def test_strings_and_bools_are_no_coordinates() -> None:
    refused({"goal": ["1", "2"]}, "goal: .*'1' is not a number")
    refused({"goal": [False, 2.0]}, "goal: .*False is not a number")
    refused({"pedestrians": [{"id": 5, "position": ["2", "2"]}]}, r"pedestrians\[0\]\.position")
    refused({"pedestrians": [{"id": 5, "position": [2, 2], "loop": "no"}]}, "loop: expected true")


def test_unknown_options_are_refused_with_the_known_ones() -> None:
    err = refused({"gaol": [1.0, 1.0]}, "unknown reset option 'gaol'")
    assert "['checkpoints', 'constraints', 'goal', 'hazards', 'mission'" in str(err)
    refused({"goal": [1.5, 3.0], "mission": {"goal": [1.5, 3.0]}}, "goal: give the goal inside")


def test_points_inside_an_obstacle_say_so_and_where_free_space_is() -> None:
    # The box is the 0.6 m square round (7.2, 3.8).
    err = refused({"goal": [7.2, 3.8]}, r"goal=\[7\.2, 3\.8\] is not free space")
    assert "inside object 'box'" in str(err) and "nearest free space" in str(err)
    refused({"start": [7.2, 3.8, 0.0]}, "start=.*inside object 'box'")
    refused({"checkpoints": [[7.2, 3.8]]}, r"checkpoints\[0\]: .*inside object 'box'")
    via = {"task": "goto", "goal": [1.5, 3.0], "via": [[7.2, 3.8]]}
    refused({"mission": via}, r"via\[0\]: .*inside object 'box'.*nearest free space")
    refused({"pedestrians": [{"id": 5, "position": [7.2, 3.8]}]}, r"pedestrians\[0\].*not free")


def test_bad_options_leave_the_env_as_it_was() -> None:
    e = env()
    e.reset(seed=3)
    before = e.np_random.bit_generator.state
    pose = (e.robot.x, e.robot.y)
    with pytest.raises(OptionError):
        e.reset(seed=9, options={"goal": "kitchen"})
    assert e.np_random.bit_generator.state == before and (e.robot.x, e.robot.y) == pose


@pytest.mark.parametrize(
    ("polygon", "match"),
    [
        ([[0, 0], [1, 0], [0, 0]], "at least 3 distinct"),
        ([[0, 0], [1, 1], [2, 2]], "not a simple polygon with an area"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "crossing itself"),
        ([[0, 0], [1, math.inf], [1, 1]], "coordinates must be finite"),
        ([[0, 0], [1, 0], [1, True]], "True is not a number"),
        ([[0, 0], [1, 0], [1e-9, 1e-9]], "no area"),
        ("square", "expected at least 3"),
    ],
)
def test_constraint_polygons_are_checked(polygon: Any, match: str) -> None:
    with pytest.raises(ConstraintError, match=match):
        polygon_from(polygon, "p")
    with pytest.raises(OptionError, match=rf"reset option constraints\[0\].*{match}"):
        env().reset(options={"constraints": [{"kind": "potential_obstacle", "polygon": polygon}]})


def test_constraint_polygons_must_lie_on_the_map() -> None:
    big = [[0, 0], [30, 0], [30, 30]]
    refused(
        {"constraints": [{"kind": "safety_zone", "polygon": big, "margin": 0.2}]},
        r"constraints\[0\]: corner \(30, 0\) lies outside map 'apartment'",
    )
    refused({"obstacles": [big]}, r"obstacles\[0\]: corner \(30, 0\) lies outside")
    refused({"obstacles": 5}, "obstacles: expected a list of polygons")


def test_constraint_errors_are_input_errors() -> None:
    assert issubclass(ConstraintError, OptionError) and issubclass(ConstraintError, InputError)
    with pytest.raises(InputError, match="name: expected a name"):
        constraint_from_dict(
            {"kind": "safety_zone", "name": [1], "polygon": [[0, 0], [1, 0], [1, 1]]}
        )
    with pytest.raises(InputError, match="finite"):
        Mission("goto", goal=(math.nan, 0.0))


def test_constraint_objects_are_checked_as_their_dicts_are() -> None:
    from shapely.geometry import Polygon

    from lim2n.envs.constraints import PotentialObstacle

    bowtie = PotentialObstacle("p", Polygon([(0, 0), (1, 1), (1, 0), (0, 1)]))
    refused({"constraints": [bowtie]}, r"constraints\[0\] \(p\)\.polygon: .*crossing itself")
    refused({"hazards": [PotentialObstacle("e", Polygon())]}, r"hazards\[0\] \(e\).*no area")
