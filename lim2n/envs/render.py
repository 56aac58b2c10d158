"""OpenCV drawing of a frame: map, objects, robot, laser rays, goal and trail.

The renderer reads the env as a :class:`~lim2n.envs.state.RenderState` only.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numpy as np

from lim2n.config import ConfigError

if TYPE_CHECKING:
    from lim2n.envs.config import RenderConfig
    from lim2n.envs.state import RenderState
    from lim2n.envs.world import World

# BGR is OpenCV's order; frames are converted to RGB at the end.
WALL = (60, 60, 60)
FURNITURE = (150, 150, 150)
RANDOM = (90, 110, 150)
INVISIBLE = (170, 200, 235)
FLOOR = (250, 250, 250)
UNKNOWN = (205, 205, 205)  # a grid's unexplored cells (as map viewers show them)
REGION = (150, 120, 90)
ROBOT = (200, 110, 30)
RAY = (200, 200, 250)
HIT = (40, 40, 210)
GOAL = (60, 170, 60)
TRAIL = (230, 160, 90)
TEXT = (40, 40, 40)
PEDESTRIAN = (60, 140, 240)
TOLD = (230, 170, 60)  # what the robot was told: merged virtual obstacles (blue)
TRUTH = (40, 40, 220)  # ground truth hazards (red outline)
ZONE = (0, 140, 255)  # safety zones (orange)
ROUTE = (200, 120, 0)
VIP = (0, 200, 200)
ORCA_PEDESTRIAN = (170, 90, 200)


MAX_FRAME_PIXELS = 4096 * 4096
"""The most pixels a frame may have (48 MiB of RGB): a bigger map needs a smaller
``render.pixels_per_metre``."""


def frame_size(width: float, height: float, pixels_per_metre: float) -> tuple[int, int]:
    """The ``(width, height)`` in pixels of a frame of a ``width`` x ``height`` m map, at least
    one pixel each; refused with a :class:`ConfigError` naming ``render.pixels_per_metre``
    when it has more than :data:`MAX_FRAME_PIXELS` pixels."""
    w = max(1, round(width * pixels_per_metre))
    h = max(1, round(height * pixels_per_metre))
    if w * h > MAX_FRAME_PIXELS:
        most = math.sqrt(MAX_FRAME_PIXELS / (width * height))
        raise ConfigError(
            f"render.pixels_per_metre: {pixels_per_metre:g} px/m draws the {width:g} x "
            f"{height:g} m map as {w} x {h} pixels, more than the {MAX_FRAME_PIXELS:,} a frame "
            f"may have; use at most {math.floor(most * 10) / 10:g} px/m"
        )
    return w, h


class Renderer:
    """Draws frames of one world; the static background is drawn once per episode layout."""

    def __init__(self, world: World, config: RenderConfig) -> None:
        self.world = world
        self.config = config
        self.scale = config.pixels_per_metre
        self.size = frame_size(world.map.width, world.map.height, self.scale)
        self._layout_id = -1
        self._background = np.zeros((self.size[1], self.size[0], 3), np.uint8)

    def px(self, xy: np.ndarray) -> np.ndarray:
        """Map metres (..., 2) to integer image pixels (x right, y down)."""
        xy = np.asarray(xy, dtype=np.float64)
        x0, _, _, y1 = self.world.map.bounds
        out = np.stack([(xy[..., 0] - x0) * self.scale, (y1 - xy[..., 1]) * self.scale], -1)
        return np.round(out).astype(np.int32)

    def _draw_grid(self, img: np.ndarray) -> None:
        """An occupancy map's cells: occupied as walls, unknown grey, the rest floor."""
        grid = self.world.map.grid
        assert grid is not None
        cells = np.full((*grid.cells.shape, 3), FLOOR, np.uint8)
        cells[grid.unknown] = UNKNOWN
        cells[grid.occupied] = WALL
        # The grid spans the map's rectangle, as the frame does.
        img[:] = cv2.resize(cells, self.size, interpolation=cv2.INTER_NEAREST)

    def _draw_regions(self, img: np.ndarray) -> None:
        """Named areas (rooms): a thin outline and the name in the top-left corner."""
        for region in self.world.map.regions:
            pts = self.px(region.polygon)
            cv2.polylines(img, [pts], True, REGION, 1, cv2.LINE_AA)
            x, y = int(pts[:, 0].min()) + 4, int(pts[:, 1].min()) + 12
            label = region.name.replace("_", " ")
            cv2.putText(img, label, (x, y), cv2.FONT_HERSHEY_SIMPLEX, 0.35, REGION, 1, cv2.LINE_AA)

    def _draw_background(self) -> None:
        img = np.full((self.size[1], self.size[0], 3), FLOOR, np.uint8)
        m = self.world.map
        if m.grid is not None:
            self._draw_grid(img)
        self._draw_regions(img)
        for obj in m.objects:
            pts = self.px(obj.polygon)
            if obj.laser_visible and m.grid is not None:
                # Already in the grid: the object only names a place there.
                cv2.polylines(img, [pts], True, FURNITURE, 1, cv2.LINE_AA)
            elif obj.laser_visible:
                cv2.fillPoly(img, [pts], FURNITURE, cv2.LINE_AA)
            else:
                cv2.fillPoly(img, [pts], INVISIBLE, cv2.LINE_AA)
                cv2.polylines(img, [pts], True, (120, 150, 200), 1, cv2.LINE_AA)
            c = self.px(np.mean(obj.polygon, axis=0))
            label = obj.name.replace("_", " ")
            (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.35, 1)
            # Keep labels of objects against a wall inside the image.
            lx = int(min(max(c[0] - tw / 2, 2), self.size[0] - tw - 2))
            ly = int(min(max(c[1] + th / 2, th + 2), self.size[1] - 2))
            cv2.putText(img, label, (lx, ly), cv2.FONT_HERSHEY_SIMPLEX, 0.35, TEXT, 1, cv2.LINE_AA)
        for sq in self.world.layout.random_squares:
            cv2.fillPoly(img, [self.px(sq)], RANDOM, cv2.LINE_AA)
        for s in self.world.layout.random_segments:
            a, b = self.px(s[:2]), self.px(s[2:])
            cv2.line(img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), RANDOM, 3, cv2.LINE_AA)
        walls = [m.boundary_segments()]
        walls += [np.concatenate([w[:-1], w[1:]], axis=1) for w in m.walls]
        for segs in walls:
            for s in segs:
                a, b = self.px(s[:2]), self.px(s[2:])
                cv2.line(img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), WALL, 4, cv2.LINE_AA)
        self._background = img

    def draw(self, env: RenderState) -> np.ndarray:
        """One RGB frame (height, width, 3) of ``env``'s current state."""
        if self._layout_id != id(self.world.layout):
            self._draw_background()
            self._layout_id = id(self.world.layout)
        img = self._background.copy()
        self.draw_constraints(img, env)
        robot = env.robot
        x, y, theta = robot.pose
        origin = self.px(np.array([x, y]))
        o = (int(origin[0]), int(origin[1]))
        angles = theta + env.lidar.angles
        hits = np.stack([x + env.scan * np.cos(angles), y + env.scan * np.sin(angles)], -1)
        hit_px = self.px(hits)
        stride = max(1, self.config.ray_stride)
        for h in hit_px[::stride]:
            cv2.line(img, o, (int(h[0]), int(h[1])), RAY, 1, cv2.LINE_AA)
        range_max = env.lidar.config.range_max
        for h, r in zip(hit_px, env.scan, strict=True):
            if r < range_max:
                cv2.circle(img, (int(h[0]), int(h[1])), 2, HIT, -1, cv2.LINE_AA)
        if self.config.trail and len(env.trail) > 1:
            cv2.polylines(img, [self.px(np.array(env.trail))], False, TRAIL, 2, cv2.LINE_AA)
        self.draw_pedestrians(img, env)
        self.draw_goal(img, env.goal, GOAL)
        if not np.array_equal(env.target, env.goal):
            self.draw_goal(img, env.target, (40, 140, 230))
        rad = max(2, round(robot.radius * self.scale))
        cv2.circle(img, o, rad, ROBOT, -1, cv2.LINE_AA)
        tip = self.px(
            np.array([x + robot.radius * math.cos(theta), y + robot.radius * math.sin(theta)])
        )
        cv2.line(img, o, (int(tip[0]), int(tip[1])), (255, 255, 255), 2, cv2.LINE_AA)
        text = f"t={env.steps * env.config.dt:5.1f}s  v={robot.v:.2f} m/s  w={robot.w:+.2f} rad/s"
        cv2.putText(img, text, (8, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, TEXT, 1, cv2.LINE_AA)
        return np.ascontiguousarray(img[:, :, ::-1])

    def draw_goal(self, img: np.ndarray, xy: np.ndarray, color: tuple[int, int, int]) -> None:
        """A target marker at ``xy`` (m)."""
        g = self.px(np.asarray(xy))
        c = (int(g[0]), int(g[1]))
        r = max(4, round(0.15 * self.scale))
        cv2.circle(img, c, r, color, 2, cv2.LINE_AA)
        cv2.drawMarker(img, c, color, cv2.MARKER_CROSS, r * 2, 2, cv2.LINE_AA)

    def draw_pedestrians(self, img: np.ndarray, env: RenderState) -> None:
        """Pedestrian discs (orange: SFM, purple: ORCA) with id labels and velocity arrows."""
        crowd = env.crowd
        for i in range(len(crowd)):
            p = self.px(crowd.positions[i])
            c = (int(p[0]), int(p[1]))
            colour = ORCA_PEDESTRIAN if crowd.is_orca[i] else PEDESTRIAN
            cv2.circle(img, c, max(3, round(crowd.radii[i] * self.scale)), colour, -1, cv2.LINE_AA)
            # The arrow shows where the pedestrian will be in one second.
            tip = self.px(crowd.positions[i] + crowd.velocities[i])
            cv2.arrowedLine(
                img, c, (int(tip[0]), int(tip[1])), (30, 30, 30), 2, cv2.LINE_AA, 0, 0.3
            )
            label = crowd.names[i] or str(int(crowd.ids[i]))
            cv2.putText(
                img,
                label,
                (c[0] + 8, c[1] - 8),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.4,
                TEXT,
                1,
                cv2.LINE_AA,
            )

    def draw_constraints(self, img: np.ndarray, env: RenderState) -> None:
        """Told constraints filled (blue: potential obstacles, orange: safety zones), ground
        truth hazards outlined in red, the told route and the VIP."""
        from lim2n.envs.constraints import vertices

        overlay = img.copy()
        for c in env.constraints:
            colour = ZONE if c.kind == "safety_zone" else TOLD
            cv2.fillPoly(overlay, [self.px(vertices(c.region))], colour, cv2.LINE_AA)
        cv2.addWeighted(overlay, 0.35, img, 0.65, 0, dst=img)
        for c in env.hazards:
            cv2.polylines(img, [self.px(vertices(c.region))], True, TRUTH, 2, cv2.LINE_AA)
            if c.kind == "safety_zone":
                cv2.polylines(img, [self.px(vertices(c.footprint))], True, ZONE, 1, cv2.LINE_AA)
        via = [np.asarray(v.xy) for v in env.mission.via]
        if via:
            pts = self.px(
                np.array([env.robot.position if not env.trail else env.trail[0], *via, env.goal])
            )
            cv2.polylines(img, [pts], False, ROUTE, 1, cv2.LINE_AA)
            for k, v in enumerate(via):
                p = self.px(v)
                r = max(3, round(env.config.task.via_radius * self.scale))
                cv2.circle(img, (int(p[0]), int(p[1])), r, ROUTE, 1, cv2.LINE_AA)
                cv2.putText(
                    img,
                    str(k + 1),
                    (int(p[0]) - 4, int(p[1]) + 4),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    0.4,
                    ROUTE,
                    1,
                    cv2.LINE_AA,
                )
        for cp in env.checkpoints:
            p = self.px(np.asarray(cp.xy))
            cv2.drawMarker(img, (int(p[0]), int(p[1])), TRUTH, cv2.MARKER_SQUARE, 8, 1)
        slot = env.task.vip_slot
        if slot >= 0:
            p = self.px(env.crowd.positions[slot])
            r = round((env.crowd.radii[slot] + 0.1) * self.scale)
            cv2.circle(img, (int(p[0]), int(p[1])), r, VIP, 2, cv2.LINE_AA)
