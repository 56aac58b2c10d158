"""Map format v2 and Nav2 occupancy maps: loading, semantics, errors, the grid's outline."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lim2n.envs.lidar import Lidar, LidarConfig
from lim2n.envs.occupancy import GridError, OccupancyGrid, nav2_cells
from lim2n.envs.static_map import MapError, StaticMap

NAV2 = Path(__file__).parent / "data" / "nav2"


def write(tmp_path: Path, text: str, name: str = "map.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def nav2(tmp_path: Path, pixels: np.ndarray, extra: str = "", mode: str = "L") -> Path:
    Image.fromarray(pixels, mode=mode).save(tmp_path / "m.png")
    return write(
        tmp_path,
        "image: m.png\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n" + extra,
        "m.yaml",
    )


# -- Nav2 maps -------------------------------------------------------------------------------
def test_the_test_flat_loads_with_its_origin_unknown_cells_and_walls() -> None:
    m = StaticMap.load(NAV2 / "flat.yaml")
    assert m.grid is not None
    assert m.bounds == pytest.approx((-1.0, -0.5, 5.0, 2.5))
    assert m.grid.cells.shape == (60, 120)
    # The unexplored corner x 4..5, y 2..2.5 (minus its wall) is unknown, not free.
    assert m.grid.cells[m.grid.cell_of(4.5, 2.2)] == -1  # type: ignore[index]
    assert m.grid.cells[m.grid.cell_of(0.0, 0.0)] == 0  # type: ignore[index]
    assert m.grid.cells[m.grid.cell_of(0.0, 0.75)] == 100  # type: ignore[index]  # corridor wall
    negated = StaticMap.load(NAV2 / "flat_negate.yaml")
    assert negated.grid is not None
    assert np.array_equal(negated.grid.cells, m.grid.cells)


def test_the_lidar_sees_the_grids_walls_at_their_range() -> None:
    m = StaticMap.load(NAV2 / "flat.yaml")
    lidar = Lidar(LidarConfig(num_beams=4))  # behind, right, ahead, left
    ranges = lidar.scan((0.0, 0.0, 0.0), m.segments())
    assert ranges.tolist() == pytest.approx([0.9, 0.4, 4.9, 0.7])
    # Through the kitchen door (x 0.2..1.0) the beam reaches the kitchen's top wall.
    up = lidar.scan((0.6, 0.0, math.pi / 2), m.segments())[2]
    assert up == pytest.approx(2.4)


def test_the_grid_outline_is_merged_runs_on_cell_edges() -> None:
    grid = StaticMap.load(NAV2 / "flat.yaml").grid
    assert grid is not None
    seg = grid.segments()
    assert len(seg) < 40  # a few dozen runs, not one edge per cell
    axis_aligned = (seg[:, 0] == seg[:, 2]) | (seg[:, 1] == seg[:, 3])
    assert axis_aligned.all()
    on_edges = np.abs((seg - np.array([-1.0, -0.5] * 2)) / 0.05 % 1.0)
    assert np.all((on_edges < 1e-6) | (on_edges > 1 - 1e-6))


def test_trinary_thresholds_are_strict_and_alpha_is_averaged_in() -> None:
    # occ = 1 - shade: exactly at a threshold is neither occupied nor free.
    shade = np.array([[0.0, 0.375, 0.37, 1.0, 0.75, 0.76, 0.5]])
    cells = nav2_cells(shade, None, "trinary", False, 0.625, 0.25)
    assert cells.tolist() == [[100, -1, 100, 0, -1, 0, -1]]
    # A transparent white pixel is averaged with its alpha: (3 * 1 + 0) / 4 = 0.75 shade.
    cells = nav2_cells(np.array([[1.0]]), np.array([[0.0]]), "trinary", False, 0.65, 0.196)
    assert cells.tolist() == [[-1]]
    assert nav2_cells(shade, None, "trinary", True, 0.625, 0.25)[0, 0] == 0  # negate


def test_scale_and_raw_modes() -> None:
    shade = np.array([[1.0, 0.0, 0.5, 0.5]])
    alpha = np.array([[1.0, 1.0, 1.0, 0.5]])
    cells = nav2_cells(shade, alpha, "scale", False, 0.65, 0.25)
    # (0.5 - 0.25) / 0.4 * 100 = 62.5, and rint rounds half to even as C's std::rint does.
    assert cells.tolist() == [[0, 100, 62, -1]]
    raw = nav2_cells(np.array([[0.0, 50 / 255, 100 / 255, 101 / 255, 1.0]]), None, "raw", False,
                     0.65, 0.25)  # fmt: skip
    assert raw.tolist() == [[0, 50, 100, -1, -1]]


def test_a_nav2_png_with_an_origin_offset(tmp_path: Path) -> None:
    px = np.full((20, 30), 254, dtype=np.uint8)
    px[0, :] = 0  # the top row is the top of the map
    m = StaticMap.load(nav2(tmp_path, px))
    assert m.bounds == pytest.approx((1.0, 2.0, 4.0, 4.0))
    assert m.grid is not None and m.grid.cell_of(2.0, 3.95) == (0, 10)
    assert m.grid.cells[0].tolist() == [100] * 30 and not m.grid.unknown.any()


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("mode: fancy\n", "mode: expected one of trinary, scale, raw"),
        ("negate: 2\n", "negate: expected 0 or 1"),
        ("colour: red\n", "unknown field 'colour'"),
    ],
)
def test_bad_nav2_fields_name_the_file_and_field(tmp_path: Path, extra: str, needle: str) -> None:
    path = nav2(tmp_path, np.full((4, 4), 254, dtype=np.uint8), extra)
    with pytest.raises(MapError, match=needle) as err:
        StaticMap.load(path)
    assert "m.yaml" in str(err.value)


def test_missing_image_rotation_and_thresholds_are_refused(tmp_path: Path) -> None:
    base = "resolution: 0.05\norigin: [0, 0, 0]\n"
    with pytest.raises(MapError, match=r"no\.pgm'?: no such file"):
        StaticMap.load(write(tmp_path, "image: no.pgm\n" + base))
    Image.fromarray(np.full((4, 4), 254, dtype=np.uint8)).save(tmp_path / "ok.pgm")
    with pytest.raises(MapError, match="rotated maps are not supported"):
        StaticMap.load(write(tmp_path, "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0.3]\n"))
    with pytest.raises(MapError, match="free_thresh < occupied_thresh"):
        StaticMap.load(write(tmp_path, f"image: ok.pgm\n{base}free_thresh: 0.7\n"))
    with pytest.raises(MapError, match="missing 'resolution'"):
        StaticMap.load(write(tmp_path, "image: ok.pgm\norigin: [0, 0, 0]\n"))
    (tmp_path / "bad.pgm").write_bytes(b"not an image")
    with pytest.raises(MapError, match="cannot be read"):
        StaticMap.load(write(tmp_path, "image: bad.pgm\n" + base))


def test_a_ros_occupancy_grid_message() -> None:
    # ROS data is row-major from the bottom row up; values outside -1..100 are unknown.
    grid = OccupancyGrid.from_ros([0, 100, -1, 0, 0, 120], 3, 2, 0.5, (-1.0, 0.0))
    assert grid.cells.tolist() == [[0, 0, -1], [0, 100, -1]]
    assert grid.cell_of(-0.75, 0.25) == (1, 0)
    m = StaticMap.from_grid(grid, "robot", regions=[{"name": "dock", "center": [-0.5, 0.5],
                                                     "size": [0.4, 0.4]}])  # fmt: skip
    assert m.bounds == pytest.approx((-1.0, 0.0, 0.5, 1.0)) and m.region("dock").name == "dock"
    with pytest.raises(GridError, match="2 cells for a 3 x 2 grid"):
        OccupancyGrid.from_ros([0, 0], 3, 2, 0.5, (0.0, 0.0))


# -- format v2 -------------------------------------------------------------------------------
def test_the_overlay_names_things_on_the_grid() -> None:
    m = StaticMap.load(NAV2 / "flat_named.yaml")
    assert m.name == "nav2_flat" and m.grid is not None
    assert m.bounds == pytest.approx((-1.0, -0.5, 5.0, 2.5))
    assert m.obstacle_polygons() == []  # the fridge and the bed are in the grid already
    assert m.object("refrigerator").name == "fridge"
    assert m.region("hallway").name == "corridor"
    assert [r.name for r in m.regions] == ["kitchen", "bedroom", "corridor"]
    assert len(m.segments()) == len(StaticMap.load(NAV2 / "flat.yaml").segments())


def test_size_is_optional_and_bounds_come_from_what_the_map_holds(tmp_path: Path) -> None:
    walls = StaticMap.load(
        write(tmp_path, "walls:\n  - [[-2, -1], [6, -1], [6, 3], [-2, 3], [-2, -1]]\n")
    )
    assert walls.bounds == (-2.0, -1.0, 6.0, 3.0) and walls.origin == (-2.0, -1.0)
    objects = StaticMap.load(
        write(
            tmp_path,
            "objects:\n  - {name: sofa, center: [2, 2], size: [2, 1]}\n"
            "  - {name: tv, center: [6, 4], size: [1, 0.5]}\n",
        )
    )
    # Objects alone get a metre of room around them.
    assert objects.bounds == pytest.approx((0.0, 0.5, 7.5, 5.25))
    rooms = StaticMap.load(
        write(tmp_path, "regions:\n  - {name: hall, polygon: [[0, 0], [5, 0], [5, 2], [0, 2]]}\n")
    )
    assert rooms.bounds == (0.0, 0.0, 5.0, 2.0) and rooms.region("hall").shape.area == 10.0


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (
            "size: [4, 4]\nobjects:\n  - {name: a, center: [1, 1], size: [1, 1]}\n"
            "regions:\n  - {name: a, center: [2, 2], size: [1, 1]}\n",
            r"regions\[0\]: name 'a' is used twice",
        ),
        ("size: [4, 4]\nregions:\n  - {name: r, center: [9, 1], size: [1, 1]}\n",
         r"regions\[0\] \(r\): point .* outside the map"),
        ("size: [4, 4]\nregions:\n  - {name: r, center: [1, 1], size: [1, 1], laser_visible: no}\n",
         r"regions\[0\]: unknown field 'laser_visible'"),
        ("size: [4, 4]\nregions: {name: r}\n", "regions: expected a list"),
        ("occupancy: none.yaml\n", "occupancy: .*none.yaml.*no such file"),
        ("occupancy: [1]\n", "occupancy: expected a Nav2 map YAML path"),
    ],
)  # fmt: skip
def test_bad_v2_entries_name_the_file_entry_and_field(
    tmp_path: Path, text: str, needle: str
) -> None:
    with pytest.raises(MapError, match=needle) as err:
        StaticMap.load(write(tmp_path, text))
    assert "map.yaml" in str(err.value)


def test_an_overlay_with_a_size_is_refused(tmp_path: Path) -> None:
    (tmp_path / "flat.yaml").write_text((NAV2 / "flat.yaml").read_text())
    (tmp_path / "flat.pgm").write_bytes((NAV2 / "flat.pgm").read_bytes())
    with pytest.raises(MapError, match="occupancy map's size is its grid's"):
        StaticMap.load(write(tmp_path, "occupancy: flat.yaml\nsize: [3, 3]\n", "named.yaml"))


def test_the_apartment_is_unchanged() -> None:
    m = StaticMap.load("apartment")
    assert m.origin == (0.0, 0.0) and m.bounds == (0.0, 0.0, 10.0, 8.0)
    assert m.grid is None and m.regions == ()
    assert len(m.segments()) == 4 + 2 + 4 * 9  # boundary, two walls, nine visible objects
