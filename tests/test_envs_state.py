"""The env's interfaces: NavState and its parts, the crowd's VIP steering, and the one
pedestrian-model Protocol that SFM and ORCA implement."""

import math

import numpy as np
import pytest

from lim2n.envs import NavEnv
from lim2n.envs.orca import OrcaCrowd, segments_to_obstacles
from lim2n.envs.pedestrian_model import PedestrianBatch, PedestrianModel
from lim2n.envs.pedestrians import Crowd, PedestrianConfig, PedestrianSpec
from lim2n.envs.sfm import SocialForceModel
from lim2n.envs.state import NavState, ObservedState, RenderState, TaskCrowd, TaskState
from lim2n.envs.world import World, WorldConfig
from lim2n.hw.observation import LaserScanData, NavEnvAdapter, TrackedCrowd


def test_nav_env_is_a_nav_state_and_a_render_state() -> None:
    env = NavEnv({"pedestrians": {"count": 2}})
    env.reset(seed=0)
    assert isinstance(env, NavState) and isinstance(env, RenderState)
    assert isinstance(env.crowd, TaskCrowd)


def test_hw_adapter_is_a_nav_state() -> None:
    adapter = NavEnvAdapter()
    adapter.set_mission({"task": "goto", "goal": {"xy": [2.0, 0.0]}})
    adapter.update_scan(LaserScanData(np.full(720, 3.0), -math.pi, math.pi / 360))
    adapter.update_odometry(0.0, 0.0, 0.0)
    adapter.observe()  # a task now: ``target`` is defined
    for proto in (NavState, TaskState, ObservedState):
        assert isinstance(adapter, proto)
    assert isinstance(adapter.crowd, TaskCrowd)


def test_tracked_crowd_holds_no_simulation_state() -> None:
    crowd = TrackedCrowd(0.25, vip=5)
    crowd.set(np.array([5]), np.array([[1.0, 2.0]]), np.array([[0.5, 0.0]]), 0.0)
    for name in ("goals", "speeds", "pinned", "routes"):
        assert not hasattr(crowd, name)
    crowd.hold(0)
    crowd.steer(0, np.array([3.0, 3.0]))  # a real person is not steered
    np.testing.assert_array_equal(crowd.positions, [[1.0, 2.0]])
    np.testing.assert_array_equal(crowd.velocities, [[0.5, 0.0]])


def one_pedestrian(speed: float = 0.7) -> tuple[Crowd, World, np.random.Generator]:
    world = World(WorldConfig())
    rng = np.random.default_rng(0)
    world.reset(rng, randomize=False)
    crowd = Crowd(PedestrianConfig(count=0))
    spec = PedestrianSpec(7, np.array([3.0, 2.2]), route=[np.array([8.0, 2.2])], speed=speed)
    crowd.reset(rng, world, np.array([1.0, 6.0]), [spec])
    return crowd, world, rng


def walk(crowd: Crowd, world: World, rng: np.random.Generator, steps: int) -> None:
    for _ in range(steps):
        crowd.step(rng, world, 0.1, np.array([1.0, 6.0]), np.zeros(2), 0.2)


def test_hold_stands_a_pedestrian_still_and_steer_walks_it_at_its_own_speed() -> None:
    crowd, world, rng = one_pedestrian(speed=0.7)
    slot = crowd.index_of(7)
    crowd.hold(slot)
    assert crowd.pinned[slot] and crowd.speeds[slot] == 0.0
    np.testing.assert_array_equal(crowd.goals[slot], crowd.positions[slot])
    start = crowd.positions[slot].copy()
    walk(crowd, world, rng, 20)
    assert math.dist(crowd.positions[slot], start) < 0.05
    goal = np.array([4.5, 2.2])  # along the open stretch at y 2.2
    crowd.steer(slot, goal)
    assert crowd.speeds[slot] == 0.7  # its walking speed, kept while held
    np.testing.assert_array_equal(crowd.goals[slot], goal)
    walk(crowd, world, rng, 60)
    assert math.dist(crowd.positions[slot], goal) < 0.4
    # Steered goals are never renewed by the crowd, even once reached.
    np.testing.assert_array_equal(crowd.goals[slot], goal)


def test_guided_vip_is_steered_through_the_crowd_methods() -> None:
    env = NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}})
    mission = {"task": "guide", "vip": 5, "goal": {"xy": [7.5, 2.2]}}
    vip = {"id": 5, "position": [2.6, 2.2], "speed": 0.6}
    env.reset(seed=0, options={"start": [3.5, 2.2, 0.0], "mission": mission, "pedestrians": [vip]})
    slot = env.crowd.index_of(5)
    assert env.crowd.pinned[slot] and env.crowd.speeds[slot] == 0.0  # held at the start
    env.step(np.array([1.0, 0.0]))  # the robot pulls ahead: the VIP walks after it
    assert env.crowd.speeds[slot] == 0.6
    assert env.crowd.goals[slot][0] < env.robot.x


def test_sfm_and_orca_are_pedestrian_models_and_move_like_step() -> None:
    segments = np.array([[0.0, 0.0, 10.0, 0.0], [0.0, 4.0, 10.0, 4.0]])
    batch = PedestrianBatch(
        positions=np.array([[1.0, 2.0], [5.0, 2.1]]),
        velocities=np.array([[0.5, 0.0], [-0.5, 0.0]]),
        goals=np.array([[9.0, 2.0], [0.5, 2.0]]),
        preferred_speeds=np.array([0.8, 0.9]),
        radii=np.array([0.25, 0.25]),
        others_pos=np.array([[3.0, 3.0]]),
        others_vel=np.array([[0.0, -0.3]]),
        others_radius=np.array([0.2]),
        walls=segments,
    )
    sfm = SocialForceModel()
    orca = OrcaCrowd(segments_to_obstacles(segments))
    for model in (sfm, orca):
        assert isinstance(model, PedestrianModel)
    args = (batch.positions, batch.velocities, batch.goals, batch.preferred_speeds, batch.radii)
    others = (batch.others_pos, batch.others_vel, batch.others_radius)
    for got, want in (
        (sfm.move(batch, 0.1), sfm.step(*args, segments, 0.1, *others)),
        (orca.move(batch, 0.1), OrcaCrowd(orca.obstacles).step(*args, 0.1, *others)),
    ):
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("seed", [0, 1])
def test_crowd_moves_sfm_and_orca_pedestrians_together(seed: int) -> None:
    world = World(WorldConfig())
    rng = np.random.default_rng(seed)
    world.reset(rng, randomize=False)
    crowd = Crowd(PedestrianConfig(count=4, orca_fraction=0.5))
    crowd.reset(rng, world, np.array([1.0, 6.0]))
    assert crowd.is_orca.any() and (~crowd.is_orca).any()
    start = crowd.positions.copy()
    walk(crowd, world, rng, 10)
    assert np.all(np.isfinite(crowd.positions))
    assert np.all(np.hypot(*(crowd.positions - start).T) > 0.0)
