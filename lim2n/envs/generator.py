"""Seeded procedural homes: rooms, corridors, doorways, furniture, hazards, regions, people.

:func:`generate_home` draws a flat of ``size`` m a side, splits it into rooms (guillotine
splits, or a corridor with rooms either side of it; now and then a corner walled off as
the neighbours', an L), joins the rooms by doorways of
``door_width`` m in the interior walls (a random spanning tree of the rooms that share a
long enough wall, plus now and then a loop), and furnishes each room from a vocabulary of
its room type: pieces against the walls and in the open, thin things (chair legs, poles,
narrow shelves) and laser-invisible hazards (rugs, mats, puddles). Every room is a region
named by its type, and 2-3 named people come with it.

Validity is by construction and checked on the raster of the :class:`~lim2n.envs.world.World`
the map makes: a disc of radius ``robot_radius + clearance`` can travel between every two
rooms and reach a point beside every object and hazard, with the hazards taken as
obstacles (so each is avoidable), and nothing stands in a doorway. A draw that fails is
redrawn from the next sub-seed of the same seed; a home is never returned unchecked. The
result goes through :meth:`StaticMap.from_dict`, the path a user's map takes.

The map is named ``gen_<seed>``: no generated home takes a built-in map's name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from shapely.geometry import LineString, Polygon, box

from lim2n.config import ConfigError, num, validate
from lim2n.envs.static_map import StaticMap, rectangle
from lim2n.envs.world import World, WorldConfig


class GenerationError(RuntimeError):
    """No valid home came out of ``max_attempts`` draws of a seed."""


@dataclass(frozen=True)
class HomeGenConfig:
    """How :func:`generate_home` draws a home."""

    size: tuple[float, float] = num((8.0, 16.0), ge=4.0, le=40.0, unit="m")
    """Range of each side of the flat in m."""
    rooms: tuple[int, int] = num((1, 5), ge=1, le=8)
    """Range of the number of rooms (a corridor not counted)."""
    min_room_side: float = num(2.6, ge=2.0, le=10.0, unit="m")
    """Least side of a room in m."""
    corridor_probability: float = num(0.35, ge=0.0, le=1.0)
    """Chance of a corridor (with rooms either side) where the flat has room for one."""
    l_shape_probability: float = num(0.3, ge=0.0, le=1.0)
    """Chance, where there is no corridor, that a corner of the flat is walled off (an L)."""
    corridor_width: tuple[float, float] = num((1.2, 1.6), ge=1.0, le=4.0, unit="m")
    """Range of a corridor's width in m."""
    door_width: tuple[float, float] = num((0.8, 1.2), ge=0.7, le=3.0, unit="m")
    """Range of a doorway's width in m."""
    extra_door_probability: float = num(0.3, ge=0.0, le=1.0)
    """Chance of one more doorway than a spanning tree needs (a loop)."""
    furniture: tuple[int, int] = num((2, 5), ge=0, le=12)
    """Range of the pieces of furniture per room."""
    thin_share: float = num(0.3, ge=0.0, le=1.0)
    """Share of the pieces that are thin things (chair legs, poles, narrow shelves)."""
    hazards: tuple[int, int] = num((1, 4), ge=0, le=8)
    """Range of the laser-invisible hazards per home."""
    people: tuple[int, int] = num((2, 3), ge=0, le=8)
    """Range of the named people per home."""
    robot_radius: float = num(0.2, gt=0, le=1.0, unit="m")
    """The robot's radius in m for the reachability check."""
    clearance: float = num(0.1, ge=0, le=1.0, unit="m")
    """Extra free space in m beyond the radius that every passage keeps."""
    max_attempts: int = num(60, ge=1, le=1000)
    """Draws of a seed before :class:`GenerationError`."""

    def __post_init__(self) -> None:
        validate(self, "generator", recursive=False)
        for name in ("size", "rooms", "corridor_width", "door_width", "furniture", "hazards"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ConfigError(f"generator.{name}: must be [min, max], got {[lo, hi]}")
        if self.people[0] > self.people[1] or self.people[1] > len(NAMES):
            raise ConfigError(f"generator.people: must be [min, max] <= {len(NAMES)}")


# -- vocabulary -------------------------------------------------------------------------

# (name, length range, depth range, aliases, placement): "wall" stands flush with a wall,
# length along it; "open" stands 0.8 m or more off every wall.
Piece = tuple[str, tuple[float, float], tuple[float, float], tuple[str, ...], str]

FURNITURE: dict[str, list[Piece]] = {
    "living_room": [
        ("sofa", (1.8, 2.4), (0.8, 0.95), ("couch", "settee"), "wall"),
        ("armchair", (0.7, 0.9), (0.7, 0.9), ("chair", "easy chair"), "open"),
        ("coffee_table", (0.9, 1.3), (0.5, 0.7), ("low table",), "open"),
        ("tv_stand", (1.2, 1.8), (0.35, 0.5), ("tv", "television"), "wall"),
        ("bookshelf", (0.8, 1.6), (0.3, 0.4), ("bookcase", "shelves"), "wall"),
        ("sideboard", (1.2, 1.8), (0.4, 0.5), ("buffet",), "wall"),
        ("potted_plant", (0.4, 0.6), (0.4, 0.6), ("plant",), "open"),
    ],
    "kitchen": [
        ("kitchen_counter", (1.6, 3.0), (0.6, 0.65), ("counter", "worktop"), "wall"),
        ("fridge", (0.6, 0.75), (0.6, 0.75), ("refrigerator",), "wall"),
        ("dining_table", (1.2, 1.6), (0.8, 1.0), ("table",), "open"),
        ("kitchen_cabinet", (0.8, 1.2), (0.4, 0.6), ("cupboard", "cabinet"), "wall"),
        ("kitchen_island", (1.2, 1.8), (0.7, 0.9), ("island",), "open"),
        ("bin", (0.3, 0.4), (0.3, 0.4), ("trash can", "rubbish bin"), "wall"),
    ],
    "bedroom": [
        ("bed", (1.9, 2.1), (1.2, 1.8), ("double bed",), "wall"),
        ("wardrobe", (1.2, 2.0), (0.55, 0.65), ("closet",), "wall"),
        ("nightstand", (0.4, 0.5), (0.4, 0.5), ("bedside table",), "wall"),
        ("dresser", (0.8, 1.2), (0.45, 0.5), ("chest of drawers",), "wall"),
        ("laundry_basket", (0.4, 0.5), (0.35, 0.45), ("basket",), "open"),
    ],
    "study": [
        ("desk", (1.2, 1.6), (0.6, 0.8), ("writing desk", "computer desk"), "wall"),
        ("office_chair", (0.55, 0.65), (0.55, 0.65), ("chair",), "open"),
        ("bookshelf", (0.8, 1.6), (0.3, 0.4), ("bookcase", "shelves"), "wall"),
        ("filing_cabinet", (0.45, 0.5), (0.55, 0.65), ("file cabinet",), "wall"),
        ("printer_table", (0.6, 0.8), (0.5, 0.6), ("printer",), "wall"),
    ],
    "bathroom": [
        ("bathtub", (1.5, 1.7), (0.7, 0.8), ("bath", "tub"), "wall"),
        ("sink", (0.5, 0.7), (0.4, 0.5), ("washbasin",), "wall"),
        ("toilet", (0.4, 0.45), (0.6, 0.7), ("loo", "wc"), "wall"),
        ("washing_machine", (0.6, 0.6), (0.6, 0.6), ("washer",), "wall"),
    ],
    "hallway": [
        ("shoe_rack", (0.6, 1.0), (0.3, 0.35), ("shoe shelf",), "wall"),
        ("console_table", (0.8, 1.2), (0.25, 0.3), ("hall table",), "wall"),
    ],
}

# Thin things: what a laser catches in a few rays and a robot clips with a corner.
THIN: list[Piece] = [
    ("chair", (0.42, 0.48), (0.04, 0.06), ("seat",), "legs"),
    ("coat_stand", (0.06, 0.1), (0.06, 0.1), ("coat rack", "hat stand"), "open"),
    ("floor_lamp", (0.05, 0.08), (0.05, 0.08), ("lamp", "standing lamp"), "open"),
    ("narrow_shelf", (0.8, 1.2), (0.12, 0.2), ("wall shelf", "rack"), "wall"),
    ("drying_rack", (0.9, 1.2), (0.05, 0.08), ("clothes horse",), "open"),
    ("umbrella_stand", (0.1, 0.12), (0.1, 0.12), ("umbrella holder",), "wall"),
]

HAZARDS: list[tuple[str, tuple[float, float], tuple[float, float], tuple[str, ...]]] = [
    ("rug", (1.2, 2.2), (0.8, 1.4), ("carpet", "mat")),
    ("yoga_mat", (1.7, 1.9), (0.6, 0.65), ("exercise mat",)),
    ("puddle", (0.4, 0.9), (0.3, 0.7), ("spill", "wet floor")),
    ("bath_mat", (0.7, 0.9), (0.45, 0.55), ("mat",)),
    ("toy_pile", (0.5, 0.9), (0.4, 0.7), ("toys", "lego")),
]

ROOM_ALIASES: dict[str, tuple[str, ...]] = {
    "living_room": ("lounge", "sitting room"),
    "kitchen": ("cooking area",),
    "bedroom": ("sleeping room",),
    "study": ("office", "work room"),
    "bathroom": ("washroom",),
    "hallway": ("corridor", "hall"),
}

NAMES = (
    "Robin", "Alex", "Sam", "Jordan", "Ines", "Kai", "Mara", "Theo", "Lena", "Omar",
    "Yuki", "Noor", "Priya", "Felix", "Ada", "Luca", "Zoe", "Ravi", "Elif", "Hugo",
)  # fmt: skip

OUTSIDE = "outside"
"""The kind of a piece of the rectangle that is not part of the home (the notch of an L)."""
WALL_GAP = 0.03
"""Gap in m between a piece flush with a wall and the wall's line."""
ROOM_AREA = 45.0
"""The most floor area in m^2 per room, as far as the range of rooms allows."""
FURNITURE_AREA = 10.0
"""One more piece of furniture per this many m^2 of a room."""
DOOR_DEPTH = 1.0
"""How far in m either side of a doorway nothing stands."""
ROOM_REACHED = 0.8
"""The least share of a room's free floor (for the robot's disc) that the rest reaches."""
STUB_ROOM = 5.0
"""The least longer side in m of a room that may get a wall end of its own."""
STUB_PROBABILITY = 0.4
"""Chance of such a wall end in a room that may have one."""


Rect = tuple[float, float, float, float]  # x0, y0, x1, y1


@dataclass
class _Room:
    rect: Rect
    kind: str = ""
    name: str = ""


def _r(x: float) -> float:
    return round(float(x), 3)


def _uniform(rng: np.random.Generator, lo: float, hi: float, step: float = 0.05) -> float:
    # A range closed by rounding (a 2.0 m wall less a door of 1.2000000000000002 m and its
    # 0.8 m of jambs) is the point ``lo``, not an error mid-training.
    return round(float(rng.uniform(lo, max(lo, hi))) / step) * step


# -- layout -----------------------------------------------------------------------------


def _split(
    rng: np.random.Generator, rect: Rect, n: int, side: float, along: int | None
) -> list[Rect]:
    """``rect`` cut into up to ``n`` rooms of at least ``side`` m a side; ``along`` fixes the
    cutting axis (0: cuts across x), else each cut crosses the longer side."""
    pieces = [rect]
    while len(pieces) < n:
        options = []
        for i, (x0, y0, x1, y1) in enumerate(pieces):
            w, h = x1 - x0, y1 - y0
            axis = along if along is not None else (0 if w >= h else 1)
            length = w if axis == 0 else h
            if length >= 2 * side:
                options.append((w * h, i, axis, length))
        if not options:
            break
        _, i, axis, length = max(options)
        x0, y0, x1, y1 = pieces.pop(i)
        lo, hi = max(side, 0.35 * length), min(length - side, 0.65 * length)
        cut = _uniform(rng, lo, hi, 0.1)
        cut = min(max(cut, side), length - side)
        if axis == 0:
            pieces += [(x0, y0, x0 + cut, y1), (x0 + cut, y0, x1, y1)]
        else:
            pieces += [(x0, y0, x1, y0 + cut), (x0, y0 + cut, x1, y1)]
    return pieces


def _shared(a: Rect, b: Rect) -> tuple[int, float, float, float] | None:
    """The wall two rooms share: (axis, fixed coordinate, start, end); axis 0 is a wall at
    constant x. None if they share none."""
    eps = 1e-6
    for axis in (0, 1):
        lo_a, hi_a = (a[0], a[2]) if axis == 0 else (a[1], a[3])
        lo_b, hi_b = (b[0], b[2]) if axis == 0 else (b[1], b[3])
        if abs(hi_a - lo_b) < eps or abs(hi_b - lo_a) < eps:
            fixed = hi_a if abs(hi_a - lo_b) < eps else lo_a
            s0, s1 = (a[1], a[3]) if axis == 0 else (a[0], a[2])
            t0, t1 = (b[1], b[3]) if axis == 0 else (b[0], b[2])
            lo, hi = max(s0, t0), min(s1, t1)
            if hi - lo > eps:
                return axis, fixed, lo, hi
    return None


def _layout(
    rng: np.random.Generator, cfg: HomeGenConfig, width: float, height: float
) -> list[_Room]:
    n = int(rng.integers(cfg.rooms[0], cfg.rooms[1] + 1))
    # No barn: a big flat has more rooms (about one per 30 m^2, within the range).
    n = min(cfg.rooms[1], max(n, math.ceil(width * height / ROOM_AREA)))
    side = cfg.min_room_side
    long_axis = 0 if width >= height else 1
    short = height if long_axis == 0 else width
    cw = _uniform(rng, *cfg.corridor_width, 0.1)
    rooms: list[_Room] = []
    if n >= 2 and short >= 2 * side + cw and rng.random() < cfg.corridor_probability:
        # A corridor along the long side, rooms either side of it, each opening onto it.
        a = _uniform(rng, side, short - side - cw, 0.1)
        if long_axis == 0:
            halves = [(0.0, 0.0, width, a), (0.0, a + cw, width, height)]
            hall: Rect = (0.0, a, width, a + cw)
        else:
            halves = [(0.0, 0.0, a, height), (a + cw, 0.0, width, height)]
            hall = (a, 0.0, a + cw, height)
        k = max(1, n // 2)
        for half, m in zip(halves, (k, n - k), strict=True):
            rooms += [_Room(r) for r in _split(rng, half, m, side, along=long_axis)]
        rooms.append(_Room(hall, kind="hallway"))
    else:
        l_shape = rng.random() < cfg.l_shape_probability
        pieces = _split(rng, (0.0, 0.0, width, height), n + int(l_shape), side, None)
        rooms = [_Room(r) for r in pieces]
        if l_shape:
            # An L (or a notch): a corner piece of under a third of the floor belongs to
            # the neighbours, walled off, no door, no region.
            corners = [
                r
                for r in rooms
                if (r.rect[0] == 0.0 or r.rect[2] == width)
                and (r.rect[1] == 0.0 or r.rect[3] == height)
                and (r.rect[2] - r.rect[0]) * (r.rect[3] - r.rect[1]) < width * height / 3
            ]
            if corners and len(rooms) >= 3:
                corners[int(rng.integers(len(corners)))].kind = OUTSIDE
    _name_rooms(rooms)
    return rooms


def _name_rooms(rooms: list[_Room]) -> None:
    """Room types by size: the largest is the living room, the smallest of four or more the
    bathroom; repeated types are numbered."""
    plain = sorted(
        (r for r in rooms if not r.kind),
        key=lambda r: -(r.rect[2] - r.rect[0]) * (r.rect[3] - r.rect[1]),
    )
    order = ["living_room", "kitchen", "bedroom", "study", "bedroom", "study", "bedroom"]
    for i, r in enumerate(plain):
        r.kind = order[i % len(order)]
    if len(plain) >= 4:
        plain[-1].kind = "bathroom"
    seen: dict[str, int] = {}
    for r in rooms:
        seen[r.kind] = seen.get(r.kind, 0) + 1
        r.name = r.kind if seen[r.kind] == 1 else f"{r.kind}_{seen[r.kind]}"


def _doors(
    rng: np.random.Generator, cfg: HomeGenConfig, rooms: list[_Room]
) -> list[tuple[int, int, int, float, float, float]] | None:
    """Doorways (room a, room b, axis, fixed, from, to) joining every room, or None."""
    pairs = []
    for i in range(len(rooms)):
        for j in range(i + 1, len(rooms)):
            s = _shared(rooms[i].rect, rooms[j].rect)
            if OUTSIDE in (rooms[i].kind, rooms[j].kind):
                continue
            if s is not None and s[3] - s[2] >= cfg.door_width[1] + 0.8:
                pairs.append((i, j, s))
    order = list(rng.permutation(len(pairs)))
    # A corridor's doors first: every room on it opens onto it.
    hall = [k for k, r in enumerate(rooms) if r.kind == "hallway"]
    order.sort(key=lambda k: 0 if (pairs[k][0] in hall or pairs[k][1] in hall) else 1)
    parent = list(range(len(rooms)))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    chosen, spare = [], []
    for k in order:
        i, j, _ = pairs[k]
        if find(i) != find(j):
            parent[find(i)] = find(j)
            chosen.append(k)
        else:
            spare.append(k)
    if len({find(i) for i, r in enumerate(rooms) if r.kind != OUTSIDE}) != 1:
        return None
    if spare and rng.random() < cfg.extra_door_probability:
        chosen.append(spare[0])
    doors = []
    for k in chosen:
        i, j, (axis, fixed, lo, hi) = pairs[k]
        w = _uniform(rng, *cfg.door_width, 0.05)
        c = _uniform(rng, lo + 0.4 + w / 2, hi - 0.4 - w / 2, 0.05)
        doors.append((i, j, axis, fixed, c - w / 2, c + w / 2))
    return doors


def _walls(
    rooms: list[_Room], doors: list[tuple[int, int, int, float, float, float]]
) -> list[list[list[float]]]:
    """Interior walls: every stretch two rooms share, less its doorways."""
    walls = []
    for i in range(len(rooms)):
        for j in range(i + 1, len(rooms)):
            s = _shared(rooms[i].rect, rooms[j].rect)
            if s is None:
                continue
            axis, fixed, lo, hi = s
            gaps = sorted((d[4], d[5]) for d in doors if {d[0], d[1]} == {i, j})
            spans, at = [], lo
            for g0, g1 in gaps:
                spans.append((at, g0))
                at = g1
            spans.append((at, hi))
            for a, b in spans:
                if b - a > 1e-6:
                    pts = [[fixed, a], [fixed, b]] if axis == 0 else [[a, fixed], [b, fixed]]
                    walls.append([[_r(x), _r(y)] for x, y in pts])
    return walls


def _door_zones(doors: list[tuple[int, int, int, float, float, float]]) -> list[Polygon]:
    zones = []
    for _, _, axis, fixed, a, b in doors:
        if axis == 0:
            zones.append(box(fixed - DOOR_DEPTH, a - 0.15, fixed + DOOR_DEPTH, b + 0.15))
        else:
            zones.append(box(a - 0.15, fixed - DOOR_DEPTH, b + 0.15, fixed + DOOR_DEPTH))
    return zones


def _stub(rng: np.random.Generator, room: Rect, placer: _Placer) -> list[list[float]] | None:
    """Now and then, in a big room, a wall from one side a third of the way across: a wall
    end to turn round and a pocket behind it."""
    x0, y0, x1, y1 = room
    w, h = x1 - x0, y1 - y0
    if max(w, h) < STUB_ROOM or rng.random() > STUB_PROBABILITY:
        return None
    # The stub runs across the shorter side, from one of the long walls.
    across_x = w < h  # a stub at constant y, along x
    span, other = (w, h) if across_x else (h, w)
    length = _uniform(rng, 0.3 * span, 0.5 * span, 0.1)
    at = _uniform(rng, 1.6, other - 1.6, 0.1)
    start = bool(rng.random() < 0.5)
    if across_x:
        xa = x0 if start else x1
        xb = xa + length if start else xa - length
        pts = [[xa, y0 + at], [xb, y0 + at]]
    else:
        ya = y0 if start else y1
        yb = ya + length if start else ya - length
        pts = [[x0 + at, ya], [x0 + at, yb]]
    line = LineString(pts)
    if any(z.intersects(line.buffer(0.5)) for z in placer.zones):
        return None
    placer.solid.append(line.buffer(0.02))
    return [[_r(x), _r(y)] for x, y in pts]


# -- furniture --------------------------------------------------------------------------


class _Placer:
    """Pieces placed so far and the rules a new one must keep."""

    def __init__(self, gap: float, zones: list[Polygon]) -> None:
        self.gap = gap
        self.zones = zones
        self.solid: list[Polygon] = []
        self.soft: list[Polygon] = []
        self.objects: list[dict[str, Any]] = []
        self.counts: dict[str, int] = {}

    def fits(self, shapes: list[Polygon], room: Rect, open_: bool, soft: bool = False) -> bool:
        inner = box(room[0] + 0.01, room[1] + 0.01, room[2] - 0.01, room[3] - 0.01)
        for s in shapes:
            if not inner.contains(s):
                return False
            if any(z.intersects(s) for z in self.zones):
                return False
            if any(o.distance(s) < self.gap for o in self.solid):
                return False
            if soft and any(o.distance(s) < 0.1 for o in self.soft):
                return False
            if open_:
                walls = box(*room).exterior
                if walls.distance(s) < self.gap:
                    return False
        return True

    def name(self, base: str, aliases: tuple[str, ...]) -> tuple[str, list[str]]:
        self.counts[base] = self.counts.get(base, 0) + 1
        k = self.counts[base]
        if k == 1:
            return base, list(aliases)
        return f"{base}_{k}", [f"{a} {k}" for a in aliases]

    def add(
        self,
        base: str,
        aliases: tuple[str, ...],
        center: tuple[float, float],
        size: tuple[float, float],
        yaw: float,
        visible: bool = True,
    ) -> None:
        name, names = self.name(base, aliases)
        entry: dict[str, Any] = {
            "name": name,
            "center": [_r(center[0]), _r(center[1])],
            "size": [_r(size[0]), _r(size[1])],
        }
        if yaw:
            entry["yaw"] = _r(yaw)
        if names:
            entry["aliases"] = names
        if not visible:
            entry["laser_visible"] = False
        self.objects.append(entry)


def _shape(center: tuple[float, float], size: tuple[float, float], yaw: float) -> Polygon:
    return Polygon(rectangle(center, size, yaw))


def _against_wall(
    rng: np.random.Generator, room: Rect, length: float, depth: float
) -> tuple[tuple[float, float], tuple[float, float], float]:
    """A ``length`` x ``depth`` piece flush with one of ``room``'s walls: flush with a corner
    too, or 0.8 m or more from it."""
    x0, y0, x1, y1 = room
    side = int(rng.integers(4))
    span = (x1 - x0) if side in (0, 1) else (y1 - y0)
    free = span - length
    if free < 0:
        return (0.0, 0.0), (length, depth), 0.0
    pick = rng.random()
    if pick < 0.2:
        t = WALL_GAP
    elif pick < 0.4:
        t = free - WALL_GAP
    else:
        lo, hi = 0.8, free - 0.8
        t = float(rng.uniform(lo, hi)) if hi > lo else free / 2
    mid = t + length / 2
    off = WALL_GAP + depth / 2
    if side == 0:  # bottom wall
        return (x0 + mid, y0 + off), (length, depth), 0.0
    if side == 1:  # top wall
        return (x0 + mid, y1 - off), (length, depth), 0.0
    if side == 2:  # left wall, length along y
        return (x0 + off, y0 + mid), (depth, length), 0.0
    return (x1 - off, y0 + mid), (depth, length), 0.0


def _in_open(
    rng: np.random.Generator, room: Rect, length: float, depth: float, margin: float
) -> tuple[tuple[float, float], tuple[float, float], float]:
    x0, y0, x1, y1 = room
    yaw = float(rng.choice([0.0, 0.0, math.pi / 2, float(rng.uniform(-0.6, 0.6))]))
    r = math.hypot(length, depth) / 2 + margin
    if x1 - x0 <= 2 * r or y1 - y0 <= 2 * r:
        return (x0 + (x1 - x0) / 2, y0 + (y1 - y0) / 2), (length, depth), yaw
    c = (float(rng.uniform(x0 + r, x1 - r)), float(rng.uniform(y0 + r, y1 - r)))
    return c, (length, depth), yaw


def _furnish(rng: np.random.Generator, cfg: HomeGenConfig, room: _Room, placer: _Placer) -> None:
    x0, y0, x1, y1 = room.rect
    count = int(rng.integers(cfg.furniture[0], cfg.furniture[1] + 1))
    if cfg.furniture[1] > 0:
        count += int((x1 - x0) * (y1 - y0) / FURNITURE_AREA)
    # Each piece of the room's vocabulary and each thin thing at most once per room.
    vocab = [FURNITURE[room.kind][int(i)] for i in rng.permutation(len(FURNITURE[room.kind]))]
    thins = [THIN[int(i)] for i in rng.permutation(len(THIN))]
    for _ in range(count):
        thin = rng.random() < cfg.thin_share
        pool = thins if (thin and thins) or not vocab else vocab
        if not pool:
            break
        base, lr, dr, aliases, where = pool.pop()
        for _try in range(25):
            length, depth = _uniform(rng, *lr, 0.01), _uniform(rng, *dr, 0.01)
            if where == "legs":
                # A chair whose seat is above the laser: four legs at the corners of a square.
                c, _, yaw = _in_open(rng, room.rect, length, length, placer.gap)
                half = (length - depth) / 2
                cy, sy = math.cos(yaw), math.sin(yaw)
                legs = [
                    (c[0] + dx * cy - dy * sy, c[1] + dx * sy + dy * cy)
                    for dx, dy in ((-half, -half), (half, -half), (half, half), (-half, half))
                ]
                hull = _shape(c, (length, length), yaw)
                if placer.fits([hull], room.rect, open_=True):
                    placer.solid.append(hull)
                    for leg in legs:
                        placer.add("chair_leg", ("chair leg", "leg"), leg, (depth, depth), yaw)
                    break
                continue
            if where == "wall":
                c, size, yaw = _against_wall(rng, room.rect, length, depth)
            else:
                c, size, yaw = _in_open(rng, room.rect, length, depth, placer.gap)
            s = _shape(c, size, yaw)
            if placer.fits([s], room.rect, open_=where == "open"):
                placer.solid.append(s)
                placer.add(base, aliases, c, size, yaw)
                break


def _hazards(
    rng: np.random.Generator, cfg: HomeGenConfig, rooms: list[_Room], placer: _Placer
) -> int:
    """Place the laser-invisible hazards; how many found a place."""
    count = int(rng.integers(cfg.hazards[0], cfg.hazards[1] + 1))
    placed = 0
    for _ in range(count):
        for _try in range(60):
            room = rooms[int(rng.integers(len(rooms)))]
            pool = [h for h in HAZARDS if (h[0] == "bath_mat") == (room.kind == "bathroom")]
            if room.kind == "hallway":
                pool = [h for h in HAZARDS if h[0] == "puddle"]
            base, lr, dr, aliases = pool[int(rng.integers(len(pool)))]
            length, depth = _uniform(rng, *lr, 0.01), _uniform(rng, *dr, 0.01)
            c, size, yaw = _in_open(rng, room.rect, length, depth, 0.05)
            s = _shape(c, size, yaw)
            # On the floor, off the furniture and the doorways; check_home makes sure the
            # robot can go round it.
            if placer.fits([s], room.rect, open_=False, soft=True) and not any(
                o.distance(s) < 0.05 for o in placer.solid
            ):
                placer.soft.append(s)
                placer.add(base, aliases, c, size, yaw, visible=False)
                placed += 1
                break
    return placed


# -- the check --------------------------------------------------------------------------


def check_home(m: StaticMap, rooms: list[Rect], cfg: HomeGenConfig | None = None) -> str | None:
    """Why ``m`` is not a valid home for a robot of ``cfg.robot_radius`` +
    ``cfg.clearance`` m (None where it is): every room of ``rooms`` reachable from every
    other, a point beside every object and hazard reachable, with the hazards as
    obstacles."""
    cfg = cfg or HomeGenConfig()
    world = World(WorldConfig(num_squares=0, num_segments=0), m)
    need = cfg.robot_radius + cfg.clearance
    res = world.config.resolution
    occ = world.occupancy.copy()
    hazards = [o.polygon for o in m.objects if not o.laser_visible]
    shift = 4
    for p in hazards:
        pts = np.round(world.to_pixel(p) * (1 << shift)).astype(np.int32)
        cv2.fillPoly(occ, [pts], 255, lineType=cv2.LINE_8, shift=shift)
    free = (occ == 0).astype(np.uint8)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = 0
    dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * res
    mask = (dist >= need + res).astype(np.uint8)
    n, labels = cv2.connectedComponents(mask, connectivity=8)
    if n < 2:
        return "no free space"
    counts = np.bincount(labels.ravel(), minlength=n)
    counts[0] = 0
    main = int(np.argmax(counts))
    xs = world.origin[0] + (np.arange(world.shape[1]) + 0.5) * res
    ys = world.origin[1] + m.height - (np.arange(world.shape[0]) + 0.5) * res
    for i, (x0, y0, x1, y1) in enumerate(rooms):
        sub = labels[np.ix_((ys > y0) & (ys < y1), (xs > x0) & (xs < x1))]
        free_cells = int((sub > 0).sum())
        # Most of each room's free floor is one with the rest of the home (a pocket behind
        # a wardrobe may not be).
        if free_cells == 0 or (sub == main).sum() < ROOM_REACHED * free_cells:
            return f"room {i} is cut off"

    def reached(xy: np.ndarray) -> bool:
        col, row = world.to_pixel(xy).astype(int)
        if not (0 <= row < world.shape[0] and 0 <= col < world.shape[1]):
            return False
        return bool(labels[row, col] == main)

    step = need + 0.15
    for o in m.objects:
        poly = Polygon(o.polygon)
        ring = poly.buffer(step, join_style="mitre").exterior
        beside = [
            np.array(ring.interpolate(t, normalized=True).coords[0]) for t in np.linspace(0, 1, 24)
        ]
        if not any(reached(p) for p in beside):
            return f"object {o.name!r} cannot be reached"
    return None


# -- the generator ----------------------------------------------------------------------


def home_dict(seed: int, config: HomeGenConfig | None = None) -> dict[str, Any]:
    """The map data (the YAML format of :mod:`lim2n.envs.static_map`) of home ``seed``."""
    return _generate(seed, config or HomeGenConfig())[0]


def generate_home(seed: int, config: HomeGenConfig | None = None) -> StaticMap:
    """Home number ``seed``: the same map for the same seed and config, valid and checked."""
    return _generate(seed, config or HomeGenConfig())[1]


def _generate(seed: int, cfg: HomeGenConfig) -> tuple[dict[str, Any], StaticMap]:
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"generator seed: expected an integer >= 0, got {seed!r}")
    last = "no draw"
    for attempt in range(cfg.max_attempts):
        rng = np.random.default_rng(np.random.SeedSequence([seed, attempt]))
        data, rooms = _draw(rng, cfg, seed)
        if data is None:
            last = "no doorways joining the rooms, or too few hazards placed"
            continue
        m = StaticMap.from_dict(data, source=f"<generated gen_{seed}>")
        problem = check_home(m, rooms, cfg)
        if problem is None:
            return data, m
        last = problem
    raise GenerationError(
        f"home {seed}: no valid layout in {cfg.max_attempts} draws (last: {last})"
    )


def _draw(
    rng: np.random.Generator, cfg: HomeGenConfig, seed: int
) -> tuple[dict[str, Any] | None, list[Rect]]:
    width = _uniform(rng, *cfg.size, 0.1)
    height = _uniform(rng, *cfg.size, 0.1)
    rooms = _layout(rng, cfg, width, height)
    doors = _doors(rng, cfg, rooms)
    if doors is None:
        return None, []
    placer = _Placer(cfg.robot_radius * 2 + cfg.clearance * 2 + 0.1, _door_zones(doors))
    walls = _walls(rooms, doors)
    rooms = [r for r in rooms if r.kind != OUTSIDE]
    for room in rooms:
        stub = _stub(rng, room.rect, placer)
        if stub is not None:
            walls.append(stub)
    for room in rooms:
        _furnish(rng, cfg, room, placer)
    if _hazards(rng, cfg, rooms, placer) < cfg.hazards[0]:
        return None, []
    k = int(rng.integers(cfg.people[0], cfg.people[1] + 1))
    names = [NAMES[int(i)] for i in rng.choice(len(NAMES), size=k, replace=False)]
    data: dict[str, Any] = {
        "name": f"gen_{seed}",
        "size": [_r(width), _r(height)],
        "walls": walls,
        "objects": placer.objects,
        "regions": [
            {
                "name": r.name,
                "polygon": [
                    [_r(r.rect[0]), _r(r.rect[1])],
                    [_r(r.rect[2]), _r(r.rect[1])],
                    [_r(r.rect[2]), _r(r.rect[3])],
                    [_r(r.rect[0]), _r(r.rect[3])],
                ],
                "aliases": list(ROOM_ALIASES[r.kind]),
            }
            for r in rooms
        ],
        "people": [{"name": name, "id": i + 1} for i, name in enumerate(names)],
    }
    return data, [r.rect for r in rooms]


__all__ = ["GenerationError", "HomeGenConfig", "check_home", "generate_home", "home_dict"]
