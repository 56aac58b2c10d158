"""lim2n.hw.observation: LaserScan resampling, and the real-data adapter giving the very
observation the simulator gives for the same state."""

import math
from typing import Any

import numpy as np
import pytest

from lim2n.envs import NavEnv
from lim2n.envs.lidar import LidarConfig
from lim2n.errors import InputError
from lim2n.hw.observation import (
    BridgeError,
    LaserScanData,
    NavEnvAdapter,
    NonFiniteInput,
    NotReady,
    ScanResampler,
)

POLICY = LidarConfig(num_beams=360)  # beam i at -pi + i deg; beam 180 straight ahead


def scan_of(ranges: Any, angle_min: float, inc: float, **kw: float) -> LaserScanData:
    return LaserScanData(np.asarray(ranges, dtype=float), angle_min, inc, **kw)


def beam(deg: float) -> int:
    """The policy beam looking ``deg`` degrees left of ahead."""
    return int(round(deg)) + 180


def test_same_layout_is_identity() -> None:
    r = np.random.default_rng(0).uniform(0.2, 11.0, 360)
    out = ScanResampler(POLICY)(scan_of(r, -math.pi, 2 * math.pi / 360, range_max=12.0))
    np.testing.assert_array_equal(out, r)


def test_finer_scan_min_pools_so_a_thin_pole_survives() -> None:
    # 1440 beams over a full turn: four source beams per policy sector. A 1-beam-wide pole
    # at 1.0 m, 30 deg left, among walls at 5 m.
    n = 1440
    r = np.full(n, 5.0)
    angles = -math.pi + np.arange(n) * (2 * math.pi / n)
    r[np.argmin(np.abs(angles - math.radians(30.25)))] = 1.0
    out = ScanResampler(POLICY)(scan_of(r, -math.pi, 2 * math.pi / n, range_max=12.0))
    assert out[beam(30)] == 1.0
    assert np.count_nonzero(out < 5.0) == 1


def test_partial_fan_other_start_and_clockwise_order() -> None:
    # A 270 deg scanner (-135..135 deg), 541 beams, clockwise (negative increment): a wall
    # 2 m straight ahead, nothing elsewhere (no returns are inf).
    n = 541
    inc = -math.radians(270) / (n - 1)
    angles = math.radians(135) + inc * np.arange(n)
    r = np.where(np.abs(angles) < math.radians(10), 2.0, np.inf)
    out = ScanResampler(POLICY)(scan_of(r, math.radians(135), inc, range_min=0.1, range_max=30))
    assert np.all(out[beam(-9) : beam(9) + 1] == 2.0)
    assert out[beam(45)] == 12.0 and out[beam(-120)] == 12.0  # seen, no echo: range_max
    assert out[beam(179)] == 12.0  # behind the scanner: unseen, range_max by default
    unseen = ScanResampler(POLICY, unseen_range=0.5)(
        scan_of(r, math.radians(135), inc, range_min=0.1, range_max=30)
    )
    assert unseen[beam(179)] == 0.5 and unseen[beam(-140)] == 0.5
    assert unseen[beam(0)] == 2.0 and unseen[beam(130)] == 12.0


def test_coarser_scan_fills_empty_sectors_from_the_nearest_beam() -> None:
    # 90 beams (every 4 deg): the policy sectors in between take the nearest beam.
    n = 90
    r = np.linspace(1.0, 9.9, n)
    out = ScanResampler(POLICY)(scan_of(r, -math.pi, 2 * math.pi / n, range_max=12.0))
    assert out[0] == 1.0 and out[4] == r[1]
    assert out[1] == r[0] and out[3] == r[1]  # 1 deg from beam 0, 1 deg from beam 1
    assert np.all(np.isfinite(out))


def test_beams_read_as_rep_117() -> None:
    n = 360
    r = np.full(n, 4.0)
    r[[10, 11, 12, 13]] = [np.nan, np.inf, 0.0, 0.05]  # 0.05 < range_min 0.1: too close
    r[20] = 40.0  # beyond range_max 30: invalid, like NaN
    r[30] = -np.inf  # too close to measure
    r[50:53] = [2.0, np.nan, 5.0]  # an invalid beam takes the nearer neighbour
    res = ScanResampler(POLICY)
    out = res(scan_of(r, -math.pi, 2 * math.pi / n, range_min=0.1, range_max=30.0))
    assert out[11] == 12.0  # +inf: nothing within range_max, free
    assert np.all(out[[12, 13, 30]] == POLICY.range_min)  # an obstacle at range_min, clipped
    assert out[10] == 4.0 and out[20] == 4.0 and out[51] == 2.0  # never free space
    assert np.all(np.isfinite(out))
    assert res.invalid_fraction == pytest.approx(3 / 360)
    assert res.valid_fraction == pytest.approx(356 / 360)  # all but the 3 invalid and +inf
    # Valid but nearer than the policy lidar's range_min: clipped to it, as the simulator does.
    r[40] = 0.11
    out = res(scan_of(r, -math.pi, 2 * math.pi / n, range_min=0.1, range_max=30.0))
    assert out[40] == POLICY.range_min


def test_invalid_beams_fill_round_a_full_turn_not_round_a_fan() -> None:
    r = np.full(360, 4.0)
    r[0], r[-1] = np.nan, 1.0  # beam 0 (behind) and the last beam are neighbours on a turn
    res = ScanResampler(POLICY)
    assert res(scan_of(r, -math.pi, math.radians(1), range_max=12.0))[0] == 1.0
    fan = np.full(181, 4.0)
    fan[0], fan[-1] = np.nan, 1.0  # a 180 deg fan: its ends are far apart
    out = res(scan_of(fan, -math.pi / 2, math.radians(1), range_max=12.0))
    assert out[beam(-90)] == 4.0
    # No valid beam at all: everything reads too close, never free.
    out = res(scan_of(np.full(360, np.nan), -math.pi, math.radians(1), range_max=12.0))
    assert np.all(out == POLICY.range_min) and res.invalid_fraction == 1.0


def test_widest_invalid_run_ahead() -> None:
    r = np.full(360, 4.0)
    r[beam(-10) : beam(10) + 1] = np.nan  # 21 deg straight ahead
    r[beam(120) : beam(170)] = np.nan  # 50 deg behind on the left: not ahead
    res = ScanResampler(POLICY)
    res(scan_of(r, -math.pi, math.radians(1), range_max=12.0))
    assert res.widest_invalid(0.0, math.pi / 2) == pytest.approx(math.radians(21))
    assert res.widest_invalid(0.0, math.pi) == pytest.approx(math.radians(50))


def test_laser_mounted_backwards() -> None:
    r = np.full(360, 6.0)
    r[0] = 1.0  # laser beam 0 looks back along the laser's -x
    out = ScanResampler(POLICY, laser_yaw=math.pi)(scan_of(r, -math.pi, math.radians(1)))
    assert out[beam(0)] == 1.0  # the laser's back is the robot's front


def test_bad_scans_get_clear_errors() -> None:
    with pytest.raises(BridgeError, match="no ranges"):
        scan_of([], 0.0, 0.1)
    with pytest.raises(NonFiniteInput, match="angle_increment"):
        scan_of([1.0, 2.0], 0.0, math.nan)
    with pytest.raises(NonFiniteInput, match="angle_increment"):
        scan_of([1.0, 2.0], 0.0, math.inf)
    with pytest.raises(NonFiniteInput, match="angle_min"):
        scan_of([1.0, 2.0], math.nan, 0.1)
    with pytest.raises(BridgeError, match="angle_increment is 0"):
        scan_of([1.0, 2.0], 0.0, 0.0)
    with pytest.raises(BridgeError, match="angle_max 3 rad disagrees with 2 ranges"):
        LaserScanData(np.ones(2), 0.0, 0.1, angle_max=3.0)
    with pytest.raises(BridgeError, match="more than one turn"):
        scan_of(np.ones(100), 0.0, 0.5)
    with pytest.raises(BridgeError, match=r"range_max 0\.1 m must be above range_min 0\.2"):
        scan_of([1.0], 0.0, 0.1, range_min=0.2, range_max=0.1)
    with pytest.raises(BridgeError, match="range_min must be >= 0"):
        scan_of([1.0], 0.0, 0.1, range_min=-1.0)
    with pytest.raises(BridgeError, match="ranges must be numbers"):
        LaserScanData(["far"], 0.0, 0.1)  # type: ignore[arg-type]
    assert issubclass(BridgeError, InputError)


# -- the adapter reproduces the simulator's observation ----------------------------------------
ALL_TYPES = {
    "scan": {},
    "goal": {},
    "velocity": {},
    "pedestrians": {"k": 4},
    "local_map": {"size": 32},
}


def as_laser(env: NavEnv) -> LaserScanData:
    c = env.config.lidar
    return LaserScanData(
        env.real_scan.copy(), c.angle_min, c.angle_increment, c.range_min, c.range_max
    )


def feed(adapter: NavEnvAdapter, env: NavEnv, odom_pose: Any = None, robot_frame=False) -> Any:
    r = env.robot
    x, y, yaw = odom_pose if odom_pose is not None else r.pose
    adapter.update_scan(as_laser(env))
    adapter.update_odometry(x, y, yaw, r.v, r.w)
    crowd = env.crowd
    pos, vel = crowd.positions, crowd.velocities
    if robot_frame:
        c, s = math.cos(r.theta), math.sin(r.theta)
        rel = pos - r.position
        pos = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]], 1)
        vel = np.stack([c * vel[:, 0] + s * vel[:, 1], -s * vel[:, 0] + c * vel[:, 1]], 1)
    adapter.update_persons(pos, vel, crowd.ids, "robot" if robot_frame else "odom")
    return adapter.observe()


def assert_same(a: dict[str, np.ndarray], b: dict[str, np.ndarray], atol: float = 0.0) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, k
        if a[k].dtype == np.uint8:
            # A hit on a cell border may round to the neighbour cell after a transform.
            assert np.count_nonzero(a[k] != b[k]) <= (0 if atol == 0 else 4), k
        else:
            np.testing.assert_allclose(a[k], b[k], atol=atol, rtol=0, err_msg=k)


def random_actions(env: NavEnv, n: int) -> Any:
    rng = np.random.default_rng(1)
    for _ in range(n):
        yield np.array([rng.uniform(0.0, 1.0), rng.uniform(-1.0, 1.0)])


@pytest.mark.parametrize("seed", [0, 3])
def test_adapter_matches_simulator_goto_with_constraints_and_people(seed: int) -> None:
    cfg = {"observation": {"types": ALL_TYPES}, "pedestrians": {"count": 4}}
    env = NavEnv(cfg)
    obs, _ = env.reset(seed=seed)
    adapter = NavEnvAdapter(env.config)
    adapter.set_mission(env.mission, constraints=env.constraints)
    assert_same(feed(adapter, env), obs)
    for action in random_actions(env, 40):
        obs, _, terminated, truncated, _ = env.step(action)
        assert_same(feed(adapter, env), obs)
        np.testing.assert_array_equal(adapter.target, env.target)
        if terminated or truncated:
            break


def test_random_episodes_have_constraints_merged() -> None:
    # The seeds above must exercise the virtual obstacles, else the test proves less.
    env = NavEnv({"observation": {"types": ALL_TYPES}, "pedestrians": {"count": 4}})
    env.reset(seed=0)
    assert env.constraints and np.any(env.scan < env.real_scan)


def test_adapter_matches_simulator_guiding_with_map_to_odom_and_robot_frame_persons() -> None:
    cfg = {
        "observation": {"types": ALL_TYPES},
        "randomize_obstacles": False,
        "pedestrians": {"count": 2},
    }
    env = NavEnv(cfg)
    mission = {"task": "guide", "vip": 5, "goal": {"xy": [7.5, 2.2]}}
    vip = {"id": 5, "position": [2.6, 2.2], "speed": 0.6}
    obs, _ = env.reset(
        seed=0, options={"start": [3.5, 2.2, 0.0], "mission": mission, "pedestrians": [vip]}
    )
    # Odometry drifted: odom sits at (1, -2), turned 0.5 rad, in the map.
    t = (1.0, -2.0, 0.5)
    adapter = NavEnvAdapter(env.config, map_to_odom=t)

    def odom_pose() -> tuple[float, float, float]:
        x, y, th = env.robot.pose
        c, s = math.cos(t[2]), math.sin(t[2])
        dx, dy = x - t[0], y - t[1]
        return (c * dx + s * dy, -s * dx + c * dy, th - t[2])

    adapter.set_mission(mission)
    assert_same(feed(adapter, env, odom_pose(), robot_frame=True), obs, atol=1e-5)
    assert adapter.crowd.ids[0] == 5  # the VIP holds slot 0
    for _ in range(30):
        x, y, th = env.robot.pose
        tx, ty = env.target
        bearing = math.remainder(math.atan2(ty - y, tx - x) - th, math.tau)
        obs, *_ = env.step(np.array([0.5, np.clip(2 * bearing, -1, 1)]))
        assert_same(feed(adapter, env, odom_pose(), robot_frame=True), obs, atol=1e-5)
        np.testing.assert_allclose(adapter.target, env.target, atol=1e-6)
        assert adapter.task is not None and env.task.info() == adapter.task.info()


def test_adapter_turns_training_noise_off() -> None:
    types = {"scan": {}, "goal": {}, "pedestrians": {"position_noise": 0.3, "miss_prob": 0.5}}
    adapter = NavEnvAdapter({"observation": {"types": types}})
    ped = adapter.observation_type.parts["pedestrians"]
    assert ped.params.position_noise == 0.0 and ped.params.miss_prob == 0.0


def test_not_ready_and_nan_inputs() -> None:
    adapter = NavEnvAdapter()
    with pytest.raises(NotReady, match="no mission"):
        adapter.observe()
    adapter.set_mission('{"task": "goto", "goal": {"xy": [1.0, 2.0]}}')
    with pytest.raises(NotReady, match="no scan"):
        adapter.observe()
    adapter.update_scan(scan_of(np.full(360, 2.0), -math.pi, math.radians(1)))
    with pytest.raises(NotReady, match="no odometry"):
        adapter.observe()
    with pytest.raises(NonFiniteInput, match="yaw"):
        adapter.update_odometry(0.0, 0.0, math.nan)
    with pytest.raises(NonFiniteInput, match="person"):
        adapter.update_persons([[1.0, math.nan]], frame="odom")
    adapter.update_odometry(0.0, 0.0, 0.0, 0.1, 0.0)
    assert adapter.observe()["goal"][0] == pytest.approx(math.hypot(1, 2) / 12)
    with pytest.raises(BridgeError, match="valid JSON"):
        adapter.set_mission("{not json")
    with pytest.raises(ValueError, match="clarification"):
        adapter.set_mission({"task": "goto", "goal": None, "clarify": "which table?"})


def test_follow_waits_for_the_vip_then_keeps_it_when_lost() -> None:
    adapter = NavEnvAdapter()
    adapter.set_mission({"task": "follow", "vip": 7, "goal": None})
    adapter.update_scan(scan_of(np.full(360, 5.0), -math.pi, math.radians(1)))
    adapter.update_odometry(0.0, 0.0, 0.0)
    adapter.update_persons([[2.0, 0.0]], ids=[3], frame="robot", stamp=0.0)
    with pytest.raises(NotReady, match="VIP 7 not tracked"):
        adapter.observe()
    adapter.update_persons([[2.0, 0.0], [3.0, 1.0]], ids=[3, 7], frame="robot", stamp=0.1)
    adapter.observe()
    before = adapter.target.copy()
    adapter.update_persons([[2.0, 0.0]], ids=[3], frame="robot", stamp=0.2)  # VIP lost
    adapter.observe()
    np.testing.assert_allclose(adapter.target, before)
    assert adapter.crowd.vip_age == pytest.approx(0.1) and not adapter.completed()


def test_pose_array_persons_get_ids_and_velocities_from_motion() -> None:
    adapter = NavEnvAdapter()
    adapter.update_odometry(0.0, 0.0, 0.0)
    adapter.update_persons([[1.0, 0.0], [0.0, 3.0]], frame="odom", stamp=0.0)
    first = adapter.crowd.ids.tolist()
    adapter.update_persons([[0.0, 3.1], [1.05, 0.0]], frame="odom", stamp=0.1)
    assert adapter.crowd.ids.tolist() == first[::-1]
    np.testing.assert_allclose(adapter.crowd.velocities, [[0.0, 1.0], [0.5, 0.0]], atol=1e-9)
    adapter.update_persons([[5.0, 5.0]], frame="odom", stamp=0.2)  # nobody near: a new id
    assert adapter.crowd.ids[0] not in first


def test_from_run_needs_the_run_config(tmp_path: Any) -> None:
    (tmp_path / "model.zip").write_bytes(b"")
    with pytest.raises(BridgeError, match=r"no config\.yaml"):
        NavEnvAdapter.from_run(tmp_path / "model.zip")
