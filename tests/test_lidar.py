"""The lidar against hand-computed geometry and against the numpy reference caster."""

import math

import numpy as np
import pytest

from lim2n.envs.lidar import Lidar, LidarConfig, cast_rays, cast_rays_reference


def beam(lidar: Lidar, rel_angle: float) -> int:
    """Index of the beam pointing at ``rel_angle`` from the heading."""
    return int(np.argmin(np.abs(np.angle(np.exp(1j * (lidar.angles - rel_angle))))))


def test_wall_at_known_distance() -> None:
    wall = np.array([[3.0, -5.0, 3.0, 5.0]])
    lidar = Lidar()
    ranges = lidar.scan((1.0, 0.0, 0.0), wall)
    assert ranges[beam(lidar, 0.0)] == pytest.approx(2.0)
    # 30 degrees off the heading the wall is 2 / cos(30 deg) away.
    assert ranges[beam(lidar, math.radians(30))] == pytest.approx(2.0 / math.cos(math.radians(30)))
    assert ranges[beam(lidar, math.pi)] == lidar.config.range_max  # nothing behind


def test_heading_rotates_the_scan() -> None:
    wall = np.array([[3.0, -5.0, 3.0, 5.0]])
    lidar = Lidar()
    ranges = lidar.scan((1.0, 0.0, math.pi / 2), wall)
    # Facing +y, the wall at x = 3 lies to the right (-90 degrees).
    assert ranges[beam(lidar, -math.pi / 2)] == pytest.approx(2.0)


def test_circle_hit_and_tangent() -> None:
    circle = np.array([[5.0, 0.0, 1.0]])
    lidar = Lidar(LidarConfig(num_beams=3600))
    ranges = lidar.scan((0.0, 0.0, 0.0), circles=circle)
    assert ranges[beam(lidar, 0.0)] == pytest.approx(4.0)
    # The circle subtends asin(1/5) either side; just outside it the beam misses.
    half = math.asin(1 / 5)
    assert ranges[beam(lidar, half + 0.01)] == lidar.config.range_max
    hit = ranges[beam(lidar, half - 0.01)]
    assert hit < lidar.config.range_max
    assert hit == pytest.approx(math.sqrt(24), abs=0.3)


def test_beam_that_hits_nothing_returns_range_max() -> None:
    lidar = Lidar(LidarConfig(range_max=6.0))
    assert np.all(lidar.scan((0.0, 0.0, 0.0)) == 6.0)


def test_range_min_clips_close_hits_and_inside_circle() -> None:
    lidar = Lidar()
    wall = np.array([[0.1, -1.0, 0.1, 1.0]])
    assert lidar.scan((0.0, 0.0, 0.0), wall)[beam(lidar, 0.0)] == pytest.approx(0.15)
    inside = lidar.scan((0.0, 0.0, 0.0), circles=np.array([[0.0, 0.0, 0.5]]))
    assert np.all(inside == lidar.config.range_min)


def test_docstring_room() -> None:
    room = np.array([[0, 0, 4, 0], [4, 0, 4, 4], [4, 4, 0, 4], [0, 4, 0, 0]], float)
    ranges = Lidar(LidarConfig(num_beams=4)).scan((1.0, 2.0, 0.0), room)
    np.testing.assert_allclose(ranges, [1.0, 2.0, 3.0, 2.0])


@pytest.mark.parametrize(
    ("fov", "n"), [(2 * math.pi, 360), (2 * math.pi, 7), (math.pi, 181), (4.0, 50)]
)
def test_matches_numpy_reference_on_random_scenes(fov: float, n: int) -> None:
    rng = np.random.default_rng(n)
    cfg = LidarConfig(num_beams=n, fov=fov, range_min=0.0)
    lidar = Lidar(cfg)
    for _ in range(100):
        segs = rng.uniform(0, 10, (40, 4))
        circles = np.c_[rng.uniform(0, 10, (5, 2)), rng.uniform(0.1, 0.5, 5)]
        pose = (rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(-4, 4))
        ours = lidar.scan(pose, segs, circles)
        ref = cast_rays_reference(
            pose, segs, circles, n, cfg.angle_min, cfg.angle_increment, cfg.range_max
        )
        np.testing.assert_allclose(ours, np.clip(ref, 0.0, cfg.range_max), atol=1e-9)


def test_public_cast_rays_matches_lidar() -> None:
    segs = np.array([[2.0, -1.0, 2.0, 1.0], [-1.0, 3.0, 1.0, 3.0]])
    lidar = Lidar(LidarConfig(range_min=0.0))
    cfg = lidar.config
    np.testing.assert_array_equal(
        cast_rays((0.0, 0.0, 0.3), segs, num_beams=360, angle_min=cfg.angle_min),
        lidar.scan((0.0, 0.0, 0.3), segs),
    )


def test_noise_and_dropout_are_seeded() -> None:
    wall = np.array([[3.0, -50.0, 3.0, 50.0]])
    lidar = Lidar(LidarConfig(noise_std=0.05, dropout=0.2))
    a = lidar.scan((0.0, 0.0, 0.0), wall, rng=np.random.default_rng(1))
    b = lidar.scan((0.0, 0.0, 0.0), wall, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    clean = lidar.scan((0.0, 0.0, 0.0), wall)
    front = np.abs(lidar.angles) < 1.0
    dropped = a[front] == lidar.config.range_max
    assert 0.05 < dropped.mean() < 0.4
    err = (a[front] - clean[front])[~dropped]
    assert 0.02 < err.std() < 0.08


def test_bad_config_and_pose() -> None:
    with pytest.raises(ValueError, match="range_min < range_max"):
        LidarConfig(range_min=5.0, range_max=1.0)
    with pytest.raises(ValueError, match="dropout"):
        LidarConfig(dropout=1.5)
    with pytest.raises(ValueError, match="finite"):
        Lidar().scan((float("nan"), 0.0, 0.0))
