"""The semantic map the language layer reads: names, aliases and people over a StaticMap.

The map file format is the one :class:`lim2n.envs.static_map.StaticMap` loads (DESIGN.md,
"Semantic map YAML"), a Nav2 map included; this module adds what language needs on top of
it: phrase lookup with case, article, plural and spelling normalisation, head-noun matches
that can be ambiguous ("the table" when there are two tables), people by name, and a
compact text rendering of the map for an LLM prompt.

A *place* is anything a phrase can name: a map object (a fridge, a carpet) or a region (a
room or zone: "the kitchen", "the hallway"). Objects and regions share one namespace (the
map refuses a name used twice), so a :class:`Match` lists place names of either kind.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the env package pulls in numba and cv2; only load it when a map is read
    from lim2n.envs.static_map import MapObject, Person, Region, StaticMap

_WORD = re.compile(r"[a-z0-9]+")

# Everyday words for household things that crowd-sourced instructions use but a map's
# aliases may not list. A synonym only counts when its target word is part of an object's
# name or alias, so these never invent objects that are not on the map.
SYNONYMS: dict[str, tuple[str, ...]] = {
    "fridge": ("refrigerator", "icebox", "freezer"),
    "refrigerator": ("fridge",),
    "sofa": ("couch", "settee", "lounge"),
    "couch": ("sofa",),
    "tv": ("telly", "television", "tele"),
    "television": ("tv", "telly"),
    "bookshelf": ("bookcase", "bookshelve"),
    "shelf": ("shelve", "rack"),
    "cabinet": ("cupboard", "vitrine", "showcase"),
    "box": ("carton", "parcel", "crate", "package"),
    "counter": ("countertop", "worktop", "benchtop"),
    "carpet": ("rug", "mat", "runner"),
    "rug": ("carpet",),
    "armchair": ("recliner",),
    "chair": ("seat",),
    "table": ("desk",),
    "stand": ("unit",),
    "corridor": ("hallway", "hall", "passage"),
    "hallway": ("corridor", "hall"),
    "hall": ("hallway", "corridor"),
}

# Words that say "an area" and nothing more: a region's name ending in one ("sleeping room",
# "cooking area") is not named by the bare word, so "the room" names no region.
GENERIC_PLACE_WORDS = frozenset(
    {"room", "area", "zone", "region", "place", "spot", "space", "part", "corner", "side"}
)


def singular(word: str) -> str:
    """A crude English singular ("shelves" → "shelf", "boxes" → "box", "glass" → "glass").

    The same function runs over map names and over the instruction, so even a wrong
    singular matches consistently.
    """
    if len(word) <= 3 or word.endswith(("ss", "us", "is", "ous")):
        return word
    if word.endswith("ves") and len(word) > 4:
        return word[:-3] + "f"
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if word.endswith(("ches", "shes", "xes", "sses", "zes", "oes")):
        return word[:-2]
    if word.endswith("s"):
        return word[:-1]
    return word


def words(text: str) -> list[str]:
    """Lower-case word tokens with plurals folded ("TV-stands" → ["tv", "stand"])."""
    return [singular(w) for w in _WORD.findall(text.lower().replace("_", " "))]


@dataclass(frozen=True)
class Match:
    """What a phrase of the instruction names: one place, or several when ambiguous."""

    objects: tuple[str, ...]
    """Canonical place names (objects or regions); more than one means the phrase is
    ambiguous."""
    exact: bool
    """Whether the phrase is a full name or alias (not only a shared head noun)."""


@dataclass
class SemanticMap:
    """A :class:`StaticMap` seen by the language layer."""

    static_map: StaticMap
    _phrases: dict[tuple[str, ...], set[str]] = field(default_factory=dict, repr=False)
    _heads: dict[tuple[str, ...], set[str]] = field(default_factory=dict, repr=False)
    max_phrase: int = 1

    def __post_init__(self) -> None:
        for obj in self.static_map.objects:
            for phrase in (obj.name, *obj.aliases):
                toks = tuple(words(phrase))
                if not toks:
                    continue
                self._add(self._phrases, toks, obj.name)
                # "book shelf" and "bookshelf", "tv stand" and "tvstand"
                if len(toks) > 1:
                    self._add(self._phrases, ("".join(toks),), obj.name)
                for syn in SYNONYMS.get(toks[-1], ()):
                    self._add(self._phrases, (*toks[:-1], syn), obj.name)
                # The head noun alone ("table" for "dining table") names the object too,
                # but two objects can share it: that is the ambiguous case.
                if len(toks) > 1:
                    self._add(self._heads, toks[-1:], obj.name)
                    for syn in SYNONYMS.get(toks[-1], ()):
                        self._add(self._heads, (syn,), obj.name)
        for region in self.static_map.regions:
            for phrase in (region.name, *region.aliases):
                toks = tuple(words(phrase))
                if not toks:
                    continue
                self._add(self._phrases, toks, region.name)
                if len(toks) > 1:
                    self._add(self._phrases, ("".join(toks),), region.name)
                for syn in SYNONYMS.get(toks[-1], ()):
                    self._add(self._phrases, (*toks[:-1], syn), region.name)
                if len(toks) > 1 and toks[-1] not in GENERIC_PLACE_WORDS:
                    self._add(self._heads, toks[-1:], region.name)
        self.max_phrase = max((len(p) for p in self._phrases), default=1)

    @staticmethod
    def _add(table: dict[tuple[str, ...], set[str]], key: tuple[str, ...], name: str) -> None:
        table.setdefault(key, set()).add(name)

    # -- loading -----------------------------------------------------------------------
    @classmethod
    def load(cls, map_: StaticMap | SemanticMap | str | Path = "apartment") -> SemanticMap:
        """A semantic map from a StaticMap, a built-in map name or a YAML path (cached)."""
        if isinstance(map_, SemanticMap):
            return map_
        if isinstance(map_, str | Path):
            path = Path(map_)
            # The file's mtime is part of the key so an edited map file is read again.
            stamp = path.stat().st_mtime_ns if path.is_file() else 0
            return _load_cached(str(map_), stamp)
        return cls(map_)

    # -- lookups -----------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The map's name."""
        return self.static_map.name

    @property
    def object_names(self) -> list[str]:
        """Canonical object names in map order."""
        return [o.name for o in self.static_map.objects]

    @property
    def region_names(self) -> list[str]:
        """Canonical region names in map order."""
        return [r.name for r in self.static_map.regions]

    @property
    def place_names(self) -> list[str]:
        """Every name a plan may use: the objects, then the regions, in map order."""
        return self.object_names + self.region_names

    @property
    def people(self) -> tuple[Person, ...]:
        """The people the map names."""
        return self.static_map.people

    def object(self, name: str) -> MapObject:
        """The object with this canonical name or alias."""
        return self.static_map.object(name)

    def region(self, name: str) -> Region:
        """The region with this canonical name or alias."""
        return self.static_map.region(name)

    def place(self, name: str) -> MapObject | Region:
        """The object or region with this canonical name or alias; KeyError when neither."""
        try:
            return self.static_map.object(name)
        except KeyError:
            pass
        try:
            return self.static_map.region(name)
        except KeyError:
            raise KeyError(f"no object or region {name!r} on map {self.name!r}") from None

    def is_region(self, name: str) -> bool:
        """Whether ``name`` (canonical or an alias) names a region rather than an object."""
        try:
            self.static_map.object(name)
        except KeyError:
            return any(name == r.name or name in r.aliases for r in self.static_map.regions)
        return False

    def lookup(self, tokens: tuple[str, ...]) -> Match | None:
        """What the (normalised) word sequence ``tokens`` names, if anything."""
        if tokens in self._phrases:
            return Match(tuple(sorted(self._phrases[tokens])), True)
        if tokens in self._heads:
            return Match(tuple(sorted(self._heads[tokens])), False)
        return None

    def resolve(self, phrase: str) -> Match | None:
        """What a free-text phrase names ("the Dining Tables" → dining_table)."""
        toks = tuple(w for w in words(phrase) if w not in ("the", "a", "an", "my", "our"))
        return self.lookup(toks) if toks else None

    def person(self, name: str) -> Person | None:
        """The person called ``name`` (case-insensitive)."""
        key = name.strip().lower()
        return next((p for p in self.people if p.name.lower() == key), None)

    def person_by_id(self, vip: int) -> Person | None:
        """The named person with this id, if the map names one."""
        return next((p for p in self.people if p.id == vip), None)

    def spoken_name(self, name: str) -> str:
        """How to say a place's name in a question ("dining_table" → "dining table")."""
        return name.replace("_", " ")

    # -- prompt text -------------------------------------------------------------------
    def to_text(self) -> str:
        """A compact rendering for an LLM prompt: one line per object, per region and per
        person."""
        m = self.static_map
        if m.origin == (0.0, 0.0):
            lines = [f"map {m.name}: {m.width:g} x {m.height:g} m, origin at the lower-left corner"]
        else:
            x0, y0, x1, y1 = m.bounds
            lines = [
                f"map {m.name}: {m.width:g} x {m.height:g} m, x {x0:g}..{x1:g}, y {y0:g}..{y1:g}"
            ]
        for o in m.objects:
            if o.center is not None and o.size is not None:
                geom = (
                    f"center ({o.center[0]:g}, {o.center[1]:g}), "
                    f"size {o.size[0]:g} x {o.size[1]:g} m"
                )
                if o.yaw:
                    geom += f", yaw {o.yaw:g} rad"
            else:
                xs, ys = o.polygon[:, 0], o.polygon[:, 1]
                geom = (
                    f"polygon spanning x {xs.min():g}..{xs.max():g}, y {ys.min():g}..{ys.max():g}"
                )
            extra = []
            if o.aliases:
                extra.append("also called " + ", ".join(o.aliases))
            if not o.laser_visible:
                extra.append("the laser cannot see it")
            lines.append(f"- {o.name}: {geom}" + (f"; {'; '.join(extra)}" if extra else ""))
        for r in m.regions:
            xs, ys = r.polygon[:, 0], r.polygon[:, 1]
            geom = f"region spanning x {xs.min():g}..{xs.max():g}, y {ys.min():g}..{ys.max():g}"
            extra = ["a room or area to go to or be in, not an obstacle"]
            if r.aliases:
                extra.append("also called " + ", ".join(r.aliases))
            lines.append(f"- {r.name}: {geom}; {'; '.join(extra)}")
        if m.people:
            lines.append("people: " + ", ".join(f"{p.name} (VIP id {p.id})" for p in m.people))
        return "\n".join(lines)


@lru_cache(maxsize=16)
def _load_cached(name_or_path: str, stamp: int) -> SemanticMap:
    from lim2n.envs.static_map import StaticMap

    return SemanticMap(StaticMap.load(name_or_path))
