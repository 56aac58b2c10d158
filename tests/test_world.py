"""Map files, their validation errors, the raster and free-space sampling."""

from pathlib import Path

import numpy as np
import pytest

from lim2n.envs.static_map import MapError, StaticMap, builtin_maps
from lim2n.envs.world import World, WorldConfig


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "map.yaml"
    p.write_text(text)
    return p


def test_builtin_apartment_loads() -> None:
    assert "apartment" in builtin_maps()
    m = StaticMap.load("apartment")
    assert (m.width, m.height) == (10.0, 8.0)
    carpet = m.object("rug")
    assert carpet.name == "carpet" and not carpet.laser_visible
    assert {p.name: p.id for p in m.people}["Robin"] == 1
    # The carpet is invisible to the laser: no segment of the map runs along its edges.
    segs = m.segments()
    assert segs.shape[1] == 4
    on_carpet = np.all(np.isin(np.round(segs, 6), np.round(carpet.polygon, 6).ravel()), axis=1)
    assert not on_carpet.any()


def test_rectangle_object_with_yaw(tmp_path: Path) -> None:
    m = StaticMap.load(
        write(
            tmp_path,
            "size: [4, 4]\nobjects:\n  - {name: b, center: [2, 2], size: [2, 1], yaw: 1.5707963}\n",
        )
    )
    poly = m.object("b").polygon
    assert np.ptp(poly[:, 0]) == pytest.approx(1.0)
    assert np.ptp(poly[:, 1]) == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("objects: []\n", "missing 'size.*no walls, regions, objects"),
        ("size: [4, -1]\n", "size must be positive"),
        ("size: [4, 4]\nsize2: 1\n", "unknown top-level key 'size2'"),
        (
            "size: [4, 4]\nobjects:\n  - {name: sofa, center: [1, 1]}\n",
            r"objects\[0\] \(sofa\): needs",
        ),
        (
            "size: [4, 4]\nobjects:\n  - {name: sofa, center: [1, 1], size: [1, x]}\n",
            r"objects\[0\] \(sofa\)\.size: expected a finite number",
        ),
        (
            "size: [4, 4]\nobjects:\n  - {name: t, polygon: [[0, 0], [1, 1]]}\n",
            r"objects\[0\] \(t\)\.polygon: expected a list of at least 3",
        ),
        (
            "size: [4, 4]\nobjects:\n  - {name: t, polygon: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n",
            "not a simple polygon",
        ),
        (
            "size: [4, 4]\nobjects:\n  - {name: t, center: [9, 1], size: [1, 1]}\n",
            "outside the map",
        ),
        (
            "size: [4, 4]\nobjects:\n  - {name: t, center: [1, 1], size: [1, 1], colour: red}\n",
            "unknown field 'colour'",
        ),
        (
            "size: [4, 4]\nobjects:\n  - {name: t, center: [1, 1], size: [1, 1]}\n"
            "  - {name: t, center: [3, 3], size: [1, 1]}\n",
            "name 't' is used twice",
        ),
        ("size: [4, 4]\nwalls:\n  - [[0, 0]]\n", r"walls\[0\]: expected a list of at least 2"),
        ("size: [4, 4]\npeople:\n  - {name: Robin, id: five}\n", r"people\[0\]\.id"),
        ("size: [4, 4\n", "not valid YAML"),
        ("- 1\n- 2\n", "must be a mapping"),
    ],
)
def test_bad_map_files_name_file_entry_and_field(tmp_path: Path, text: str, message: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(MapError, match=message) as err:
        StaticMap.load(path)
    assert "map.yaml" in str(err.value)


def test_unknown_map_name_lists_builtins() -> None:
    with pytest.raises(MapError, match=r"built-in: .*apartment"):
        StaticMap.load("no_such_map")


def test_raster_marks_obstacles_and_free_space() -> None:
    world = World(WorldConfig())
    box = world.map.object("box")
    col, row = world.to_pixel(np.array(box.center)).astype(int)
    assert world.occupancy[row, col] == 255
    assert not world.is_free(np.array(box.center), 0.0)
    assert world.is_free(np.array([5.0, 4.0]), 0.2)
    # The carpet is not an obstacle.
    assert world.is_free(np.array(world.map.object("carpet").center), 0.2)


def test_sampling_respects_clearance_and_reachability() -> None:
    world = World(WorldConfig())
    rng = np.random.default_rng(0)
    for _ in range(20):
        world.reset(rng)
        start = world.sample_free(rng, 0.35)
        goal = world.sample_free(rng, 0.35, near_to=start, min_distance=3.0)
        assert world.is_free(start, 0.35) and world.is_free(goal, 0.35)
        assert np.hypot(*(goal - start)) >= 3.0


def test_random_obstacles_keep_their_gap() -> None:
    from lim2n.envs.geometry import segment_segments_distance
    from lim2n.envs.static_map import polygon_segments

    cfg = WorldConfig(obstacle_gap=0.5)
    world = World(cfg)
    rng = np.random.default_rng(1)
    for _ in range(20):
        layout = world.reset(rng)
        static = world.static_segments
        for seg in layout.random_segments:
            assert segment_segments_distance(seg, static) >= 0.5
        for sq in layout.random_squares:
            for edge in polygon_segments(sq):
                assert segment_segments_distance(edge, static) >= 0.5


def test_impossible_clearance_is_a_clear_error() -> None:
    world = World(WorldConfig())
    with pytest.raises(RuntimeError, match=r"no free cell with 5\.00 m clearance"):
        world.sample_free(np.random.default_rng(0), 5.0)


def test_bad_world_config() -> None:
    with pytest.raises(ValueError, match="square_size"):
        WorldConfig(square_size=(0.5, 0.1))
