"""The semantic map the language layer reads: names, aliases and people over a StaticMap.

The map file format is the one :class:`lim2n.envs.static_map.StaticMap` loads (DESIGN.md,
"Semantic map YAML"), a Nav2 map included; this module adds what language needs on top of
it: phrase lookup with case, article, plural and spelling normalisation, head-noun matches
that can be ambiguous ("the table" when there are two tables), people by name, and a
compact text rendering of the map for an LLM prompt. A mildly misspelt name
("refridgerator", "sofaa") matches when exactly one name is that close (:func:`typo_budget`).

A *place* is anything a phrase can name: a map object (a fridge, a carpet) or a region (a
room or zone: "the kitchen", "the hallway"). Objects and regions share one namespace (the
map refuses a name used twice), so a :class:`Match` lists place names of either kind.
"""

from __future__ import annotations

import itertools
import math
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


# Common English words that are one or two letters from a household name ("soft" and
# "sofa", "touch" and "couch", "stone" and "stove"): a word an instruction may really mean
# is never read as a misspelt name. Short function words are here so that two words run
# together ("so far") are not read as one misspelt name ("sofa") either.
COMMON_WORDS = frozenset(
    """
    a about above across after again against all along also always am an and any are around
    as at away back be been before behind being below beside best better between both but by
    came can cannot come could did do does doing done down during each either else even ever
    every far few for from front get give go going gone good got had has have he her here
    him his how i if in into is it its just keep kind last left less let like little long
    look made make many may me might more most much must my near need never new next no nor
    not now of off often on once one only onto or other our out over own part please put
    quite rather really right round said same say see shall she should side since so some
    soon still stop such sure take than that the their them then there these they thing
    this those though through till to too toward turn two under until up upon us very wait
    want was way we well went were what when where which while who whom why will with
    within without would yet you your
    able above acts also area away bake ball band bank bare barn base bath beat bell belt
    bend bent best bike bill bind bird bite blow boat body bold bolt bone book boot bore
    born boss both bowl burn busy cable cake call calm came camp card care case cash cast
    cell chain chair chance change charge cheap check chest chief child chin clear close
    coat code cold cool copy core corn cost couch count court cover crash cross crowd damp
    dark date dead deal dear deep door down drag draw drop dust each earn ease east edge
    else even ever face fact fade fail fair fall fame farm fast fate fear feed feel feet
    fell felt file fill film find fine fire firm fish five flat flow fold food foot form
    fort four free from fuel full game gate gave gift girl glad glance glass goal gold gone
    hair half hall hand hang hard harm hate have head hear heat held hell help here hide
    high hill hint hold hole home hope host hour huge hurt idea inch iron item join jump
    just keen kept kick kill king knee knew know lack lady laid lake lame land lane last
    late lead leaf lean left lend lens less life lift like limb line link list live load
    loan lock long look loop lord lose loss lost loud love luck lump made mail main make
    male mark mass meal mean meat meet mess mild mile milk mind mine miss mode mood moon
    more most move much must name near neat neck need news next nice nine node none noon
    norm nose note once only open oven pace pack page paid pain pair pale park part pass
    past path peak pick pile pink pipe plan play plot plus poem poll pool poor port pose
    post pull pure push race rain rank rare rate read real rear rely rent rest rich ride
    ring rise risk road rock role roll roof room root rope rose rule rush safe said sake
    sale salt same sand save seal seat seed seek seem seen self sell send sent ship shoe
    shop shot show shut sick side sign sing sink site size skin slip slow snow soft soil
    sold sole some song soon sort soul spin spot star stay step stone store stool stove
    such suit sure take tale talk tall tank tape task team tell tend term test text than
    that them then they thin this thus tide tile time tiny told toll tone tool torn tour
    town tree trip true tune turn twin type unit upon used user vast very view vote wage
    wait wake walk wall want ward warm wash wave weak wear week well went were west what
    when whom wide wife wild will wind wine wing wire wise wish with wood word wore work
    yard yeah year your zero zone bridge table tables house mouse horse sofas
    center centre centred centered corner clutter closing coming counted setting slide
    spell ranged string steering package disk stat waiting sitting getting putting
    letting meeting heading leading reading seating resting testing posting hosting
    shelter shelters chart chat hat cat car bar bear beer deer sheep sleep sweep steep
    flight fright light night right sight tight might eight weight height freight
    cause pause sauce cough tough rough dough though thought fought bought caught
    taught counter country county court courts coach coast toast boast roast
    """.split()  # noqa: SIM905 - a block of words reads better than 600 quoted ones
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


ORDINALS = {
    "second": "2", "third": "3", "fourth": "4", "fifth": "5", "sixth": "6",
    "seventh": "7", "eighth": "8", "ninth": "9", "tenth": "10",
}  # fmt: skip
"""Ordinal words that single out a numbered object ("the second chair" for ``chair 2``).
"first" is left out: it orders the route ("first the chair 1, then the sofa")."""


def typo_budget(n: int) -> int:
    """How many edits a misspelling may have when the shorter of it and the map word has
    ``n`` letters: none up to three letters (too many real words are that close), one up
    to eight, two from nine ("refridgerater"). Two edits on seven or eight letters read
    real words as names on the test corpus ("clutter" as *counter*, "steering" as
    *sleeping*), so they wait for nine."""
    return 0 if n <= 3 else 1 if n <= 8 else 2


def edit_distance(a: str, b: str, limit: int) -> int:
    """The optimal-string-alignment distance between ``a`` and ``b`` (insertions, deletions,
    substitutions and swaps of neighbours), or ``limit + 1`` when it is larger than
    ``limit``."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i] + [0] * len(b)
        for j, cb in enumerate(b, 1):
            cost = 0 if ca == cb else 1
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and ca == b[j - 2] and a[i - 2] == cb:
                cur[j] = min(cur[j], prev2[j - 2] + 1)
        if min(cur) > limit:
            return limit + 1
        prev2, prev = prev, cur
    return prev[-1] if prev[-1] <= limit else limit + 1


def _deletions(word: str, depth: int) -> set[str]:
    """``word`` with up to ``depth`` letters left out (the index of a symmetric-delete
    spelling search: two words within n edits share such a variant with at most n left
    out of each)."""
    out = {word}
    frontier = {word}
    for _ in range(depth):
        frontier = {w[:i] + w[i + 1 :] for w in frontier for i in range(len(w))}
        out |= frontier
    return out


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
    _vocab: frozenset[str] = field(default=frozenset(), repr=False, compare=False)
    _typo_index: dict[str, set[str]] = field(default_factory=dict, repr=False, compare=False)
    _typo_cache: dict[str, tuple[str, ...]] = field(default_factory=dict, repr=False, compare=False)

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
                # A number alone ("2" of "chair 2") names nothing: _add_numbered's heads.
                if len(toks) > 1 and not toks[-1].isdigit():
                    self._add(self._heads, toks[-1:], obj.name)
                    for syn in SYNONYMS.get(toks[-1], ()):
                        self._add(self._heads, (syn,), obj.name)
                self._add_numbered(toks, obj.name)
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
                if len(toks) > 1 and toks[-1] not in GENERIC_PLACE_WORDS and not toks[-1].isdigit():
                    self._add(self._heads, toks[-1:], region.name)
                self._add_numbered(toks, region.name)
        self.max_phrase = max((len(p) for p in self._phrases), default=1)
        self._index_spellings()

    def _add_numbered(self, toks: tuple[str, ...], name: str) -> None:
        """A numbered name ("chair 2", "table_3") is named by its words without the number
        too, but only ambiguously (a head: "the chair" with chair 1, chair 2 and the baby
        chair asks which), and exactly by an ordinal ("the second chair")."""
        if len(toks) < 2 or not toks[-1].isdigit():
            return
        base = toks[:-1]
        if base[-1].isdigit():
            return
        self._add(self._heads, base, name)
        self._add(self._heads, base[-1:], name)
        for syn in SYNONYMS.get(base[-1], ()):
            self._add(self._heads, (*base[:-1], syn), name)
            self._add(self._heads, (syn,), name)
        ordinal = next((w for w, n in ORDINALS.items() if n == toks[-1]), None)
        if ordinal is not None:
            self._add(self._phrases, (ordinal, *base), name)
            if len(base) > 1:
                self._add(self._heads, (ordinal, base[-1]), name)

    def _index_spellings(self) -> None:
        """The symmetric-delete index of the map's words, built once per map so that a
        misspelt word costs a few set look-ups (:meth:`correct`)."""
        vocab = {w for key in (*self._phrases, *self._heads) for w in key}
        self._vocab = frozenset(vocab)
        for w in vocab:
            budget = typo_budget(len(w))
            if budget and w.isalpha():
                for variant in _deletions(w, budget):
                    self._typo_index.setdefault(variant, set()).add(w)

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
        """What the (normalised) word sequence ``tokens`` names, if anything; a mildly
        misspelt name matches too (:meth:`correct`), and a misspelling equally close to two
        names matches both (so the caller asks which)."""
        found = self._lookup_exact(tokens)
        if found is not None or not tokens:
            return found
        fixes = [(t,) if t in self._vocab else self.correct(t) for t in tokens]
        if all(len(f) == 1 and f[0] == t for f, t in zip(fixes, tokens, strict=True)):
            return None
        if any(not f for f in fixes) or math.prod(len(f) for f in fixes) > MAX_SPELLINGS:
            return None
        names: set[str] = set()
        exact = True
        for spelling in itertools.product(*fixes):
            m = self._lookup_exact(spelling)
            if m is not None:
                names.update(m.objects)
                exact = exact and m.exact
        return Match(tuple(sorted(names)), exact) if names else None

    def _lookup_exact(self, tokens: tuple[str, ...]) -> Match | None:
        if tokens in self._phrases:
            return Match(tuple(sorted(self._phrases[tokens])), True)
        if tokens in self._heads:
            return Match(tuple(sorted(self._heads[tokens])), False)
        return None

    def correct(self, word: str) -> tuple[str, ...]:
        """The map words that ``word`` may be a misspelling of: the closest ones within
        their :func:`typo_budget`, with the same first letter; none for a word of the map
        itself, a common English word (:data:`COMMON_WORDS`: "soft" is not "sofa"), two such
        words run together ("sofar"), a short word or one with digits. More than one means
        the misspelling is ambiguous."""
        cached = self._typo_cache.get(word)
        if cached is not None:
            return cached
        found: tuple[str, ...] = ()
        if (
            len(word) >= 4
            and word.isalpha()
            and word not in self._vocab
            and word not in COMMON_WORDS
            and not _two_words(word)
        ):
            cands: set[str] = set()
            for variant in _deletions(word, typo_budget(len(word))):
                cands |= self._typo_index.get(variant, set())
            best: dict[str, int] = {}
            for c in cands:
                budget = typo_budget(min(len(word), len(c)))
                if c[0] != word[0] or budget == 0:
                    continue
                d = edit_distance(word, c, budget)
                if d <= budget:
                    best[c] = d
            if best:
                low = min(best.values())
                found = tuple(sorted(c for c, d in best.items() if d == low))
        if len(self._typo_cache) < MAX_TYPO_CACHE:
            self._typo_cache[word] = found
        return found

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


MAX_SPELLINGS = 8
"""Most combinations of corrected words one phrase look-up tries."""
MAX_TYPO_CACHE = 4096
"""Most words whose corrections a map remembers (an instruction has a few dozen)."""


def _two_words(word: str) -> bool:
    """Whether ``word`` is two common words run together ("sofar", "tothe")."""
    return any(word[:i] in COMMON_WORDS and word[i:] in COMMON_WORDS for i in range(1, len(word)))


@lru_cache(maxsize=16)
def _load_cached(name_or_path: str, stamp: int) -> SemanticMap:
    from lim2n.envs.static_map import StaticMap

    return SemanticMap(StaticMap.load(name_or_path))
