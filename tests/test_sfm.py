"""Behaviour of the Social Force Model core (lim2n.envs.sfm)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from lim2n.envs.sfm import FloatArray, SocialForceModel, SocialForceParams

# An 8 x 8 m room centred on the origin, as four wall segments.
ROOM = np.array(
    [[-4.0, -4.0, 4.0, -4.0], [4.0, -4.0, 4.0, 4.0], [4.0, 4.0, -4.0, 4.0], [-4.0, 4.0, -4.0, -4.0]]
)
NO_WALLS = np.zeros((0, 4))
R = 0.3


def _pair(other: tuple[float, float]) -> dict[str, FloatArray]:
    """Agent 0 at the origin walking along +x, agent 1 standing at ``other``."""
    return {
        "positions": np.array([[0.0, 0.0], list(other)]),
        "velocities": np.array([[1.0, 0.0], [0.0, 0.0]]),
        "goals": np.array([[10.0, 0.0], list(other)]),
        "preferred_speeds": np.array([1.2, 1.2]),
        "radii": np.array([R, R]),
    }


def _run(
    model: SocialForceModel,
    pos: FloatArray,
    goals: FloatArray,
    steps: int,
    segments: FloatArray = ROOM,
) -> tuple[FloatArray, FloatArray, list[FloatArray]]:
    vel = np.zeros_like(pos)
    v0 = np.full(len(pos), 1.2)
    radii = np.full(len(pos), R)
    history = [pos]
    for _ in range(steps):
        pos, vel = model.step(pos, vel, goals, v0, radii, segments, 0.1)
        history.append(pos)
    return pos, vel, history


@pytest.mark.parametrize(
    "start",
    [
        # Four agents crossing to the opposite side: a perfectly symmetric meeting in the middle.
        np.array([[-3.0, 0.0], [3.0, 0.0], [0.0, -3.0], [0.0, 3.0]]),
        # Two agents on the same line, head-on.
        np.array([[-3.0, 1.0], [3.0, 1.0]]),
        # Four agents crossing slightly off-centre.
        np.array([[-3.0, 0.4], [3.0, -0.2], [0.3, -3.0], [-0.1, 3.0]]),
    ],
    ids=["four-way", "head-on", "off-centre"],
)
def test_agents_reach_goals_in_empty_room(start: FloatArray) -> None:
    goals = -start if len(start) == 4 else start[::-1].copy()
    pos, _, history = _run(SocialForceModel(), start, goals, steps=300)

    assert np.linalg.norm(pos - goals, axis=1).max() < 0.2
    traj = np.stack(history)
    # Walls keep every body inside the room, and nobody walks through anybody.
    assert np.abs(traj).max() <= 4.0 - R + 0.02
    centre_dist = np.linalg.norm(traj[:, :, None] - traj[:, None, :], axis=-1)
    centre_dist[:, np.arange(len(start)), np.arange(len(start))] = np.inf
    assert centre_dist.min() >= 2 * R


def test_symmetric_crossing_locks_without_side_bias() -> None:
    # Documents why side_bias exists: pure central forces balance in the four-way meeting.
    start = np.array([[-3.0, 0.0], [3.0, 0.0], [0.0, -3.0], [0.0, 3.0]])
    model = SocialForceModel(SocialForceParams(side_bias=0.0))
    pos, _, _ = _run(model, start, -start, steps=300)
    assert np.linalg.norm(pos - (-start), axis=1).min() > 2.0


@pytest.mark.parametrize("angle_deg", [0.0, 60.0, 120.0, 180.0])
def test_pedestrian_repulsion_grows_as_distance_shrinks(angle_deg: float) -> None:
    model = SocialForceModel()
    u = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    distances = np.linspace(2.5, 0.62, 20)  # centre distances, far to near
    mags = []
    for d in distances:
        comp = model.forces(**_pair((d * u[0], d * u[1])), segments=NO_WALLS, components=True)
        social = comp.social[0]
        mags.append(float(np.linalg.norm(social)))
        # The push has a component away from the other agent.
        assert float(np.dot(social, -u)) > 0.0
    assert np.all(np.diff(mags) > 0.0)
    # Exponential law: e-fold per ped_range of approach, whatever the angular weight.
    b = model.params.ped_range
    expected = math.exp((distances[0] - distances[-1]) / b)
    assert mags[-1] / mags[0] == pytest.approx(expected, rel=1e-9)


def test_wall_repulsion_grows_as_distance_shrinks() -> None:
    model = SocialForceModel()
    wall = np.array([[1.0, -2.0, 1.0, 2.0]])  # vertical wall at x = 1
    mags = []
    for d in np.linspace(1.6, 0.25, 20):
        comp = model.forces(
            positions=[[1.0 - d, 0.0]],
            velocities=[[0.0, 0.0]],
            goals=[[1.0 - d, 0.0]],
            preferred_speeds=[1.2],
            radii=[R],
            segments=wall,
            components=True,
        )
        f = comp.obstacle[0]
        assert f[0] < 0.0 and f[1] == pytest.approx(0.0, abs=1e-12)
        p = model.params
        assert -f[0] == pytest.approx(p.obstacle_strength * math.exp((R - d) / p.obstacle_range))
        mags.append(-f[0])
    assert np.all(np.diff(mags) > 0.0)


def test_wall_force_comes_from_nearest_point_of_segment() -> None:
    model = SocialForceModel()
    comp = model.forces(
        positions=[[1.6, 0.8]],
        velocities=[[0.0, 0.0]],
        goals=[[1.6, 0.8]],
        preferred_speeds=[1.0],
        radii=[R],
        segments=[[-1.0, 0.0, 1.0, 0.0]],
        components=True,
    )
    # Past the segment's end the nearest point is the end point (1, 0).
    direction = comp.obstacle[0] / np.linalg.norm(comp.obstacle[0])
    np.testing.assert_allclose(direction, np.array([0.6, 0.8]), atol=1e-12)


def test_pedestrian_behind_matters_less_than_one_in_front() -> None:
    for params in (SocialForceParams(), SocialForceParams(side_bias=0.0)):
        model = SocialForceModel(params)
        front = model.forces(**_pair((1.0, 0.0)), segments=NO_WALLS, components=True).social[0]
        behind = model.forces(**_pair((-1.0, 0.0)), segments=NO_WALLS, components=True).social[0]
        side = model.forces(**_pair((0.0, 1.0)), segments=NO_WALLS, components=True).social[0]
        f, b, s = (float(np.linalg.norm(v)) for v in (front, behind, side))
        assert f > s > b > 0.0
        if params.side_bias == 0.0:
            # w(0) = 1 straight ahead, w(pi) = lambda straight behind.
            assert b / f == pytest.approx(params.anisotropy, rel=1e-12)


def test_others_repel_but_are_not_moved() -> None:
    model = SocialForceModel()
    robot = np.array([[2.0, 0.0]])
    pos = np.array([[0.0, 0.0]])
    vel = np.array([[1.2, 0.0]])
    goal = np.array([[5.0, 0.0]])
    without = model.forces(pos, vel, goal, 1.2, R, NO_WALLS)
    with_robot = model.forces(pos, vel, goal, 1.2, R, NO_WALLS, robot, None, 0.4)
    assert with_robot[0, 0] < without[0, 0]

    closest = np.inf
    for _ in range(80):
        pos, vel = model.step(pos, vel, goal, 1.2, R, NO_WALLS, 0.1, robot, [[0.0, 0.0]], 0.4)
        assert pos.shape == (1, 2) and vel.shape == (1, 2)
        closest = min(closest, float(np.linalg.norm(pos[0] - robot[0])))
    assert closest >= R + 0.4
    assert np.linalg.norm(pos[0] - goal[0]) < 0.3


def test_moving_other_coasts_during_substeps() -> None:
    # A robot approaching from ahead is felt more when its motion within the step is counted.
    model = SocialForceModel()
    args = ([[0.0, 0.0]], [[1.0, 0.0]], [[9.0, 0.0]], 1.2, R, NO_WALLS, 0.2)
    still, _ = model.step(*args, [[1.5, 0.0]], [[0.0, 0.0]], 0.3)
    coming, _ = model.step(*args, [[1.5, 0.0]], [[-1.5, 0.0]], 0.3)
    assert coming[0, 0] < still[0, 0]


def test_one_step_equals_its_substeps() -> None:
    model = SocialForceModel()  # max_substep 0.05 s: dt = 0.1 s runs as two sub-steps
    pos = np.array([[-1.0, 0.1], [1.0, -0.1], [0.0, 3.5]])
    vel = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.5]])
    goals = np.array([[3.0, 0.0], [-3.0, 0.0], [0.0, -3.0]])
    big = model.step(pos, vel, goals, 1.2, R, ROOM, 0.1)
    half = model.step(pos, vel, goals, 1.2, R, ROOM, 0.05)
    small = model.step(half[0], half[1], goals, 1.2, R, ROOM, 0.05)
    np.testing.assert_allclose(big[0], small[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(big[1], small[1], rtol=0, atol=1e-12)


def test_speed_is_capped() -> None:
    model = SocialForceModel()
    # Squeezed between a wall and a neighbour: large forces, yet speed stays <= 1.3 v0.
    pos = np.array([[3.6, 0.0], [3.1, 0.05], [0.0, 0.0]])
    vel = np.zeros((3, 2))
    goals = np.array([[4.5, 0.0], [4.5, 0.0], [3.0, 0.0]])
    v0 = np.array([1.0, 0.8, 1.5])
    for _ in range(20):
        pos, vel = model.step(pos, vel, goals, v0, R, ROOM, 0.1)
        assert np.all(np.linalg.norm(vel, axis=1) <= model.params.max_speed_factor * v0 + 1e-12)


def test_zero_preferred_speed_stands_still() -> None:
    model = SocialForceModel()
    pos, vel = model.step(
        [[0.0, 0.0], [0.5, 0.0]],
        np.zeros((2, 2)),
        [[5.0, 0.0], [0.5, 0.0]],
        [1.0, 0.0],
        R,
        NO_WALLS,
        0.1,
    )
    np.testing.assert_array_equal(pos[1], [0.5, 0.0])
    np.testing.assert_array_equal(vel[1], [0.0, 0.0])


def test_outputs_are_deterministic() -> None:
    rng = np.random.default_rng(3)
    pos = rng.uniform(-3.0, 3.0, (12, 2))
    goals = rng.uniform(-3.0, 3.0, (12, 2))
    a, va, _ = _run(SocialForceModel(), pos, goals, steps=60)
    b, vb, _ = _run(SocialForceModel(), pos, goals, steps=60)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(va, vb)


def test_inputs_are_not_mutated() -> None:
    rng = np.random.default_rng(1)
    inputs = {
        "positions": rng.uniform(-3, 3, (6, 2)),
        "velocities": rng.uniform(-1, 1, (6, 2)),
        "goals": rng.uniform(-3, 3, (6, 2)),
        "preferred_speeds": np.full(6, 1.2),
        "radii": np.full(6, R),
        "segments": ROOM.copy(),
        "others_pos": np.array([[0.0, 0.0]]),
        "others_vel": np.array([[0.5, 0.0]]),
        "others_radius": np.array([0.4]),
    }
    before = {k: v.copy() for k, v in inputs.items()}
    model = SocialForceModel()
    new_pos, new_vel = model.step(**inputs, dt=0.1)
    model.forces(*inputs.values())  # the dict is in signature order
    for k, v in inputs.items():
        np.testing.assert_array_equal(v, before[k], err_msg=k)
    assert not np.shares_memory(new_pos, inputs["positions"])
    assert not np.shares_memory(new_vel, inputs["velocities"])


def test_empty_crowd() -> None:
    pos, vel = SocialForceModel().step(
        np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), ROOM, 0.1
    )
    assert pos.shape == (0, 2) and vel.shape == (0, 2)


GOOD: dict[str, object] = {
    "positions": np.array([[0.0, 0.0], [1.0, 0.0]]),
    "velocities": np.zeros((2, 2)),
    "goals": np.ones((2, 2)),
    "preferred_speeds": np.ones(2),
    "radii": np.full(2, R),
    "segments": ROOM,
    "dt": 0.1,
}


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("positions", np.zeros((2, 3)), r"positions must have shape \(N, 2\)"),
        ("positions", np.zeros(4), r"positions must have shape"),
        ("velocities", np.zeros((3, 2)), r"velocities must have shape \(2, 2\)"),
        ("goals", np.array([[0.0, np.nan], [1.0, 1.0]]), r"goals contains NaN"),
        ("positions", np.array([[np.inf, 0.0], [1.0, 0.0]]), r"positions contains NaN or inf"),
        ("preferred_speeds", np.array([1.0, -1.0]), r"preferred_speeds must be >= 0"),
        ("preferred_speeds", np.ones(3), r"preferred_speeds must be a scalar or have shape"),
        ("radii", np.array([0.3, 0.0]), r"radii must be > 0"),
        ("segments", np.zeros((2, 3)), r"segments must have shape \(M, 4\)"),
        ("segments", np.array([[0.0, 0.0, np.nan, 1.0]]), r"segments contains NaN"),
        ("dt", 0.0, r"dt must be finite and > 0"),
        ("dt", float("nan"), r"dt must be finite and > 0"),
        ("positions", "abc", r"positions must be numeric"),
    ],
)
def test_bad_inputs_raise_value_error(key: str, value: object, match: str) -> None:
    kwargs = dict(GOOD)
    kwargs[key] = value
    with pytest.raises(ValueError, match=match):
        SocialForceModel().step(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("others", "match"),
    [
        ({"others_pos": [[0.0, 0.0]]}, r"others_radius is required"),
        ({"others_vel": [[0.0, 0.0]]}, r"without others_pos"),
        (
            {"others_pos": [[0.0, 0.0]], "others_vel": np.zeros((2, 2)), "others_radius": 0.3},
            r"others_vel must have shape \(1, 2\)",
        ),
        ({"others_pos": [[0.0, np.nan]], "others_radius": 0.3}, r"others_pos contains NaN"),
        ({"others_pos": [[0.0, 0.0]], "others_radius": -1.0}, r"others_radius must be > 0"),
    ],
)
def test_bad_others_raise_value_error(others: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SocialForceModel().step(**GOOD, **others)  # type: ignore[arg-type]


def test_params_are_validated_and_frozen() -> None:
    with pytest.raises(ValueError, match="tau must be > 0"):
        SocialForceParams(tau=0.0)
    with pytest.raises(ValueError, match=r"anisotropy must lie in \[0, 1\]"):
        SocialForceParams(anisotropy=1.5)
    with pytest.raises(ValueError, match="finite"):
        SocialForceParams(ped_strength=float("nan"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        SocialForceParams().tau = 1.0  # type: ignore[misc]
