"""Behaviour of the ORCA core (lim2n.envs.orca, RVO2 through pyrvo)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from lim2n.envs.orca import OrcaCrowd, segments_to_obstacles
from lim2n.envs.sfm import FloatArray

R = 0.3
DT = 0.1


def _oblique_wall() -> FloatArray:
    """A 1.6 x 0.2 m wall across the x-axis path at x = 2.5, tilted 45°, listed clockwise."""
    c = np.array([2.5, 0.0])
    u = np.array([1.0, 1.0]) / math.sqrt(2.0)
    n = np.array([-1.0, 1.0]) / math.sqrt(2.0)
    ccw = np.array(
        [c - 0.8 * u - 0.1 * n, c + 0.8 * u - 0.1 * n, c + 0.8 * u + 0.1 * n, c - 0.8 * u + 0.1 * n]
    )
    return ccw[::-1].copy()


def _circle(n: int, radius: float = 4.0) -> FloatArray:
    ang = np.arange(n) * 2.0 * math.pi / n
    return radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)


def _distance_to_polygon_edges(points: FloatArray, poly: FloatArray) -> FloatArray:
    best = np.full(len(points), np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab = b - a
        t = np.clip(((points - a) @ ab) / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return best


def _inside_polygon(points: FloatArray, poly: FloatArray) -> FloatArray:
    inside = np.zeros(len(points), dtype=bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        crosses = (a[1] > points[:, 1]) != (b[1] > points[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = a[0] + (points[:, 1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        inside ^= crosses & (points[:, 0] < x_at)
    return inside


@pytest.mark.parametrize("n", [4, 6])
def test_crossing_circle_with_wall_no_overlap_and_goals_reached(n: int) -> None:
    wall = _oblique_wall()
    crowd = OrcaCrowd([wall])
    pos = _circle(n)
    goals = -pos
    vel = np.zeros_like(pos)
    radii = np.full(n, R) + 0.02 * np.arange(n)  # unequal sizes on purpose
    v0 = np.full(n, 1.0)
    pair_need = radii[:, None] + radii[None, :]
    eye = np.eye(n, dtype=bool)
    for _ in range(500):
        pos, vel = crowd.step(pos, vel, goals, v0, radii, DT)
        dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
        assert np.all((dist >= pair_need - 1e-3) | eye)
        assert np.all(_distance_to_polygon_edges(pos, wall) >= radii - 1e-3)
        assert not _inside_polygon(pos, wall).any()
    assert np.linalg.norm(pos - goals, axis=1).max() < 0.05
    assert np.linalg.norm(vel, axis=1).max() < 0.1


def test_polygons_are_oriented_for_rvo2() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    closed_cw = np.vstack([square[::-1], square[-1:]])  # clockwise, closing vertex repeated

    def area(p: FloatArray) -> float:
        return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - p[:, 1] * np.roll(p[:, 0], -1)))

    crowd = OrcaCrowd([square, closed_cw], boundaries=[square * 10.0 - 5.0])
    a, b = crowd.obstacles
    assert area(a) > 0.0 and area(b) > 0.0  # obstacles counter-clockwise
    assert len(b) == 4  # the repeated closing vertex is dropped
    assert area(crowd.boundaries[0]) < 0.0  # enclosing boundary clockwise


@pytest.mark.parametrize("mode", ["boundary", "segments"])
def test_room_walls_hold_agents_in(mode: str) -> None:
    room = np.array([[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0]])
    segs = np.hstack([room, np.roll(room, -1, axis=0)])
    crowd = (
        OrcaCrowd([], boundaries=[room])
        if mode == "boundary"
        else OrcaCrowd(segments_to_obstacles(segs))
    )
    pos = np.array([[x, y] for x in (-2.0, -1.0, 0.0, 1.0) for y in (-2.0, 0.0, 2.0)])
    goals = pos + np.array([8.0, 1.0])  # outside the room: everybody presses against the east wall
    vel = np.zeros_like(pos)
    for _ in range(200):
        pos, vel = crowd.step(pos, vel, goals, 1.2, 0.25, DT)
        assert np.abs(pos).max() <= 3.0 - 0.25 + 1e-3


def test_others_are_avoided_but_not_moved() -> None:
    crowd = OrcaCrowd([])
    pos = np.array([[-3.0, 0.05], [3.0, -0.05]])
    goals = np.array([[3.0, 0.05], [-3.0, -0.05]])
    vel = np.zeros_like(pos)
    robot = np.array([[0.0, 0.0]])
    for _ in range(150):
        pos, vel = crowd.step(pos, vel, goals, 1.0, R, DT, robot, np.zeros((1, 2)), 0.4)
        assert pos.shape == (2, 2)
        assert np.linalg.norm(pos - robot, axis=1).min() >= R + 0.4 - 1e-3
    assert np.linalg.norm(pos - goals, axis=1).max() < 0.05


def test_moving_other_is_avoided_and_count_may_change() -> None:
    crowd = OrcaCrowd([])
    pos = np.array([[0.0, 0.0]])
    goal = np.array([[6.0, 0.0]])
    vel = np.zeros_like(pos)
    robot = np.array([[6.0, 0.05]])
    robot_vel = np.array([[-0.5, 0.0]])
    for k in range(120):
        if k < 60:  # the robot leaves the scene half-way through: the solver is rebuilt
            pos, vel = crowd.step(pos, vel, goal, 1.0, R, DT, robot, robot_vel, 0.3)
            robot = robot + DT * robot_vel
            assert np.linalg.norm(pos[0] - robot[0]) >= 2 * 0.3 - 1e-2
        else:
            pos, vel = crowd.step(pos, vel, goal, 1.0, R, DT)
    assert np.linalg.norm(pos[0] - goal[0]) < 0.05


def test_preferred_velocity_slows_near_goal() -> None:
    crowd = OrcaCrowd([], right_bias=0.0, arrival_radius=0.5)
    pref = crowd.preferred_velocities([[0.0, 0.0], [0.0, 0.0]], [[3.0, 0.0], [0.0, 0.25]], 1.2)
    np.testing.assert_allclose(pref, [[1.2, 0.0], [0.0, 0.6]], atol=1e-12)
    turned = OrcaCrowd([], right_bias=0.1).preferred_velocities([[0.0, 0.0]], [[3.0, 0.0]], 1.0)
    np.testing.assert_allclose(turned, [[math.cos(0.1), -math.sin(0.1)]], atol=1e-12)


def _warm_crowd() -> tuple[OrcaCrowd, FloatArray, FloatArray, FloatArray]:
    crowd = OrcaCrowd([_oblique_wall()])
    pos = _circle(6)
    goals = -pos
    vel = np.zeros_like(pos)
    for _ in range(25):
        pos, vel = crowd.step(pos, vel, goals, 1.0, R, DT)
    return crowd, pos, vel, goals


def test_pickle_round_trip_gives_same_next_step() -> None:
    crowd, pos, vel, goals = _warm_crowd()
    clone = pickle.loads(pickle.dumps(crowd))
    robot = (np.array([[0.0, -2.0]]), np.array([[0.0, 0.5]]), 0.35)
    expected = crowd.step(pos, vel, goals, 1.0, R, DT, *robot)
    got = clone.step(pos, vel, goals, 1.0, R, DT, *robot)
    np.testing.assert_array_equal(got[0], expected[0])
    np.testing.assert_array_equal(got[1], expected[1])
    assert clone.obstacles[0].tolist() == crowd.obstacles[0].tolist()


def test_deterministic_and_inputs_not_mutated() -> None:
    crowd, pos, vel, goals = _warm_crowd()
    args = (pos, vel, goals, np.full(6, 1.0), np.full(6, R), DT)
    others = (np.array([[0.0, -2.0]]), np.array([[0.0, 0.5]]), np.array([0.35]))
    before = [a.copy() for a in (*args[:5], *others)]
    first = crowd.step(*args, *others)
    second = crowd.step(*args, *others)
    fresh = _warm_crowd()[0].step(*args, *others)
    for out in (second, fresh):
        np.testing.assert_array_equal(out[0], first[0])
        np.testing.assert_array_equal(out[1], first[1])
    for a, b in zip((*args[:5], *others), before, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    ("obstacles", "match"),
    [
        ([np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])], r"self-intersects"),
        ([np.array([[0.0, 0.0], [np.nan, 1.0], [1.0, 0.0]])], r"NaN or inf"),
        ([np.zeros((3, 3))], r"shape \(K, 2\)"),
        ([np.array([[1.0, 1.0], [1.0, 1.0]])], r"at least 2 distinct vertices"),
        ([np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])], r"zero area"),
        (np.zeros((4, 2)), r"list of \(K, 2\) vertex arrays"),
    ],
)
def test_bad_obstacles_raise(obstacles: list[FloatArray], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        OrcaCrowd(obstacles)


def test_bad_settings_and_inputs_raise() -> None:
    with pytest.raises(ValueError, match="time_horizon must be finite and > 0"):
        OrcaCrowd([], time_horizon=0.0)
    with pytest.raises(ValueError, match="max_neighbors must be a non-negative integer"):
        OrcaCrowd([], max_neighbors=-1)
    crowd = OrcaCrowd([])
    ok = (np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros((2, 2)), np.ones((2, 2)))
    with pytest.raises(ValueError, match=r"positions must have shape \(N, 2\)"):
        crowd.step(np.zeros((2, 3)), *ok[1:], 1.0, R, DT)
    with pytest.raises(ValueError, match=r"goals contains NaN"):
        crowd.step(*ok[:2], np.full((2, 2), np.nan), 1.0, R, DT)
    with pytest.raises(ValueError, match=r"radii must be > 0"):
        crowd.step(*ok, 1.0, 0.0, DT)
    with pytest.raises(ValueError, match=r"dt must be finite and > 0"):
        crowd.step(*ok, 1.0, R, -0.1)
    with pytest.raises(ValueError, match=r"others_radius is required"):
        crowd.step(*ok, 1.0, R, DT, np.zeros((1, 2)))
