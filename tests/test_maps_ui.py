"""``lim2n ui --map MAP`` shows the robot's own Nav2 map, origin and all.

The page opens on it, the picture is the map's occupancy with its origin, and the page is
told the bounds to place metres.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the UI needs the 'ui' extra: pip install 'lim2n[ui]'")
pytest.importorskip("httpx", reason="FastAPI's TestClient needs httpx (the 'ui' extra)")

from fastapi.testclient import TestClient
from PIL import Image

from lim2n.cli import build_parser
from lim2n.envs.static_map import MapError
from lim2n.ui.app import build
from lim2n.ui.config import UIConfig
from lim2n.ui.picture import FREE_SHADE, SOLID_SHADE, UNKNOWN_SHADE

DATA = Path(__file__).parent / "data" / "nav2"
FLAT = str(DATA / "flat_named.yaml")
PPM = 40


def no_parse(text: str, map_name: str, backend: str) -> dict[str, Any]:
    raise AssertionError("these tests do not parse")


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(build(UIConfig(map=FLAT, pixels_per_metre=PPM), parse=no_parse))


def test_the_page_opens_on_the_map_it_was_started_with(client: TestClient) -> None:
    info = client.get("/api/info").json()
    assert info["map"] == FLAT and info["map_name"] == "nav2_flat"
    first = info["scenarios"][0]
    assert first == {"id": "free", "label": "free run on nav2_flat"}
    assert any(s["id"] == "static/1" for s in info["scenarios"])


def test_map_info_has_the_bounds_origin_and_regions(client: TestClient) -> None:
    m = client.get("/api/map").json()
    assert m["bounds"] == [-1.0, -0.5, 5.0, 2.5] and m["origin"] == [-1.0, -0.5]
    assert (m["width"], m["height"], m["occupancy"]) == (6.0, 3.0, True)
    assert [r["name"] for r in m["regions"]] == ["kitchen", "bedroom", "corridor"]
    assert m["regions"][2]["aliases"] == ["hallway", "hall"]
    assert {o["name"] for o in m["objects"]} == {"fridge", "bed", "rug"}


def pixel(img: np.ndarray, x: float, y: float) -> int:
    """The picture's grey at map point (x, y), with the origin at (-1, -0.5)."""
    return int(img[int((2.5 - y) * PPM), int((x + 1.0) * PPM)])


def test_picture_is_the_occupancy_grid_in_the_map_frame(client: TestClient) -> None:
    png = client.get("/api/map.png").content
    img = np.asarray(Image.open(io.BytesIO(png)).convert("L"))
    assert img.shape == (3 * PPM, 6 * PPM)
    assert pixel(img, 0.6, 0.15) == FREE_SHADE  # the corridor
    assert pixel(img, 2.0, 1.5) == SOLID_SHADE  # the wall between kitchen and bedroom
    assert pixel(img, -0.3, 0.75) == SOLID_SHADE  # the corridor wall left of the door
    assert pixel(img, 0.6, 0.75) == FREE_SHADE  # the kitchen door
    assert pixel(img, 4.5, 2.2) == UNKNOWN_SHADE  # never explored


def test_sketch_and_clicks_in_the_map_frame(client: TestClient) -> None:
    r = client.post("/api/sketch", json={"clicks": [[-0.5, 0.1]]})
    assert r.status_code == 200 and r.json()["items"][0]["xy"] == [-0.5, 0.1]
    r = client.post("/api/sketch", json={"clicks": [[5.4, 0.1]]})
    assert r.status_code == 422 and "-1..5 x -0.5..2.5 m" in r.json()["error"]


def test_a_map_that_cannot_be_read_fails_at_start(tmp_path: Path) -> None:
    bad = tmp_path / "robot.yaml"
    bad.write_text("image: robot.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(MapError, match=r"robot.yaml: image .*no such file"):
        build(UIConfig(map=str(bad)))
    args = build_parser().parse_args(["ui", "--map", FLAT])
    assert args.map == FLAT
