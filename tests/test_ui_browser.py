"""End to end in a real browser: Debian's chromium driven by Playwright against ``lim2n ui``.

The test starts the server on 127.0.0.1, draws a closed stroke and a route with mouse
events, clicks a goal, types an instruction, runs an episode and reads the outcome panel.
Screenshots go to ``$LIM2N_ARTIFACTS`` (default ``out/artifacts``).
"""

from __future__ import annotations

import itertools
import math
import os
import shutil
import socket
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi", reason="the UI needs the 'ui' extra: pip install 'lim2n[ui]'")
pytest.importorskip("uvicorn", reason="the UI needs the 'ui' extra: pip install 'lim2n[ui]'")
sync_api = pytest.importorskip(
    "playwright.sync_api", reason="the browser test needs playwright: pip install 'lim2n[e2e]'"
)
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
if not os.path.exists(CHROMIUM):
    pytest.skip(
        "the browser test needs Debian's chromium: apt-get install -y chromium",
        allow_module_level=True,
    )

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ARTIFACTS = Path(os.environ.get("LIM2N_ARTIFACTS", Path(__file__).parents[1] / "out" / "artifacts"))


NAV2_FLAT = Path(__file__).parent / "data" / "nav2" / "flat_named.yaml"


@pytest.fixture(scope="module")
def server() -> Iterator[str]:
    yield from _serve()


@pytest.fixture(scope="module")
def flat_server() -> Iterator[str]:
    """The UI started on a robot's own Nav2 map (origin at (-1, -0.5))."""
    yield from _serve(str(NAV2_FLAT))


def _serve(map_: str = "apartment") -> Iterator[str]:
    import uvicorn

    from lim2n.ui.app import build
    from lim2n.ui.config import UIConfig

    # The real language layer when it is installed; the page must work with what ships.
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    app = build(UIConfig(map=map_))
    srv = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="off"))
    thread = threading.Thread(target=srv.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    ready = threading.Event()
    for _ in range(200):
        if srv.started:
            ready.set()
            break
        ready.wait(0.05)
    assert srv.started, "the UI server did not start"
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    thread.join(timeout=10)
    sock.close()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


def to_client(page: Any, x: float, y: float) -> tuple[float, float]:
    """Map metres to page pixels over the canvas (pixel 0 is the map's corner x_min, y_max)."""
    box = page.locator("#canvas").bounding_box()
    scale, (x0, _, _, y1), cw = page.evaluate("() => [S.scale, S.map.bounds, S.map.width]")
    k = box["width"] / (cw * scale)
    return box["x"] + (x - x0) * scale * k, box["y"] + (y1 - y) * scale * k


def drag(page: Any, points: list[tuple[float, float]]) -> None:
    """A pen stroke through ``points`` (metres) with real mouse events."""
    page.mouse.move(*to_client(page, *points[0]))
    page.mouse.down()
    for a, b in itertools.pairwise(points):
        n = max(2, int(math.dist(a, b) / 0.05))
        for k in range(1, n + 1):
            t = k / n
            page.mouse.move(*to_client(page, a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    page.mouse.up()


def test_draw_click_type_run_and_read_the_outcome(server: str, browser: Any) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page = browser.new_page(viewport={"width": 1280, "height": 860})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(server + "/")
    page.wait_for_selector("body[data-ready='1']")
    assert page.locator("#scenario").input_value() == "static/1"

    # A closed loop around a spot the laser cannot see (drawn with a small overshoot).
    loop = [
        (5.5 + 0.45 * math.cos(a), 4.0 + 0.4 * math.sin(a))
        for a in [k * math.tau / 24 for k in range(27)]
    ]
    drag(page, loop)
    page.wait_for_selector("#items li[data-kind='potential_obstacle']")
    # A route along the bottom of the room, then up past the box.
    drag(page, [(4.6, 2.6), (8.3, 2.4), (8.4, 4.8)])
    page.wait_for_selector("#items li[data-kind='route']")
    # The goal, with the Goal tool.
    page.click("#tool-goal")
    page.mouse.click(*to_client(page, 9.0, 6.4))
    page.wait_for_selector("#items li[data-kind='goal']")
    assert page.locator("#message").text_content() == ""

    # An instruction; "Show plan" draws what the text said in its own colour.
    page.fill("#instruction", "Go to the fridge and don't step on the carpet.")
    page.click("#parse")
    page.wait_for_selector("#items li[data-source='text'][data-kind='potential_obstacle']")
    page.screenshot(path=str(ARTIFACTS / "ui_plan.png"))

    page.select_option("#speed", "0")
    page.click("#run")
    page.wait_for_selector("body[data-outcome]", timeout=120_000)
    assert page.locator("#outcome").is_visible()
    verdict = page.locator("#o-verdict").text_content() or ""
    assert "Success" in verdict, verdict
    assert page.locator("#o-alpha").text_content() == "no"
    assert page.locator("#o-gamma").text_content() == "no"
    assert page.locator("#o-time").text_content().endswith(" s")  # type: ignore[union-attr]
    path = float(page.locator("#o-path").text_content().split()[0])  # type: ignore[union-attr]
    assert path > 5.0, "the robot drove the traced route"
    assert page.evaluate("() => S.run.trail.length") > 10
    page.screenshot(path=str(ARTIFACTS / "ui.png"), full_page=True)

    # A question from the parser is shown instead of running.
    page.click("#clear")
    page.fill("#instruction", "go somewhere")
    page.click("#run")
    page.wait_for_selector("#clarify", state="visible")
    assert "Where" in (page.locator("#clarify").text_content() or "")
    assert not errors, errors
    page.close()


def test_bad_stroke_is_reported_in_the_page(server: str, browser: Any) -> None:
    page = browser.new_page(viewport={"width": 1280, "height": 860})
    page.goto(server + "/")
    page.wait_for_selector("body[data-ready='1']")
    # A stroke that is too short to mean anything, posted as the page would.
    page.evaluate("() => { S.strokes.push([[2, 2], [2.01, 2]]); refreshSketch(); }")
    page.wait_for_selector("#message.error")
    assert "stroke 0" in (page.locator("#message").text_content() or "")
    page.close()


def test_the_robots_own_map_in_the_page(flat_server: str, browser: Any) -> None:
    """Started on a Nav2 map whose origin is not (0, 0), the page opens on it and a click
    lands where it was made, in map metres."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page = browser.new_page(viewport={"width": 1280, "height": 860})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(flat_server + "/")
    page.wait_for_selector("body[data-ready='1']")
    assert page.locator("#scenario").input_value() == "free"
    assert page.evaluate("() => S.map.bounds") == [-1.0, -0.5, 5.0, 2.5]
    size = page.evaluate("() => [canvas.width, canvas.height, S.map.pixels_per_metre]")
    assert size[:2] == [6 * size[2], 3 * size[2]]
    page.click("#tool-goal")
    page.mouse.click(*to_client(page, -0.4, 0.1))
    page.wait_for_selector("#items li[data-kind='goal']")
    (click,) = page.evaluate("() => S.clicks")
    assert math.dist(click, (-0.4, 0.1)) < 0.05, click
    # The rooms are drawn as places: a region name is a goal the parser knows.
    page.fill("#instruction", "go to the bedroom")
    page.click("#clear")
    page.click("#parse")
    page.wait_for_selector("#items li[data-source='text'][data-kind='goal']")
    page.screenshot(path=str(ARTIFACTS / "ui_nav2_flat.png"))
    assert not errors, errors
    page.close()


def test_run_is_disabled_while_a_run_starts(server: str, browser: Any) -> None:
    """A second click on Run cannot start a second run into the same page: Run is disabled
    from the click until the run ends, and given back when a run is refused."""
    page = browser.new_page(viewport={"width": 1280, "height": 860})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    posts: list[str] = []
    page.on(
        "request",
        lambda r: (
            posts.append(r.url) if r.method == "POST" and r.url.endswith("/api/run") else None
        ),
    )
    page.goto(server + "/")
    page.wait_for_selector("body[data-ready='1']")
    page.click("#tool-goal")
    page.mouse.click(*to_client(page, 9.0, 6.4))
    page.wait_for_selector("#items li[data-kind='goal']")
    page.select_option("#speed", "0")
    # Three clicks in one go, as an impatient hand (or a double-click) gives them.
    state = page.evaluate(
        "() => { const b = document.getElementById('run'); b.click();"
        " const s = [b.disabled, document.body.dataset.run]; b.click(); b.click(); return s; }"
    )
    assert state == [True, "starting"]
    page.wait_for_selector("body[data-outcome]", timeout=120_000)
    assert len(posts) == 1, posts
    assert page.locator("#run").is_enabled()
    # A refused run (no goal) gives Run back with the server's message.
    page.click("#clear")
    page.fill("#instruction", "")
    page.wait_for_selector("#items li", state="detached")
    page.click("#run")
    page.wait_for_selector("#message.error")
    assert "goal" in (page.locator("#message").text_content() or "")
    assert page.locator("#run").is_enabled() and len(posts) == 2
    assert not errors, errors
    page.close()
