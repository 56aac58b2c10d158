"""The offline ``rules`` backend: an instruction in everyday English to a plan of names.

No model, no network, deterministic. It reads language rather than matching sentences:

1. *Normalise*: case, contractions, number words, distances ("half a metre", "40 cm",
   "a foot") and person references ("VIP05", "vip #5", "person three") become tokens.
2. *Mentions*: longest phrases that name a map object (names, aliases, plurals, joined
   spellings, everyday synonyms) or a person on the map.
3. *Clauses*: sentences split at punctuation and conjunctions; a clause without a verb of
   its own ("..., and the sofa") continues the previous one.
4. *Roles*: each mention takes the role of the nearest cue before it in its clause:
   destination ("go to", "head for", "take me to"), via ("passing by", "by way of",
   "stop at ... first"), avoid ("keep clear of", "stay off", "not too close to"), with
   negation turning a movement cue into avoidance ("don't step on", "never go near").
5. *Task*: follow / guide / goto from the verbs and whether a person is named.

Anything it cannot pin down — a name not on the map, a reference matching several
objects, alternatives ("the sofa or the armchair"), a missing person or destination —
becomes a clarification question that names the candidates.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from lim2n.llm.interpreter import (
    ConstraintSpec,
    PlanSpec,
    Task,
    people_list,
    places,
    who_question,
)
from lim2n.llm.semantic_map import Match, SemanticMap, singular

WIDE_MARGIN = 0.6
"""Margin in m for "keep well away from", "a safe distance", "a wide berth"."""

# -- normalisation ---------------------------------------------------------------------

_CONTRACTIONS = [
    (r"\bdon'?t\b", "do not"),
    (r"\bdoesn'?t\b", "does not"),
    (r"\bdidn'?t\b", "did not"),
    (r"\bwon'?t\b", "will not"),
    (r"\bcan'?t\b", "can not"),
    (r"\bcannot\b", "can not"),
    (r"\bshouldn'?t\b", "should not"),
    (r"\bmustn'?t\b", "must not"),
    (r"\bisn'?t\b", "is not"),
    (r"\baren'?t\b", "are not"),
    (r"\blet'?s\b", "let us"),
    (r"'s\b", ""),
    (r"\bt\.?\s?v\.?(?=\s|$|[,;!?])", "tv"),
    (r"\bv\.i\.p\.?", "vip"),
]
_CONTRACTIONS_RE = [(re.compile(p), r) for p, r in _CONTRACTIONS]

_UNITS = {
    "mm": 0.001, "millimeter": 0.001, "millimetre": 0.001,
    "cm": 0.01, "centimeter": 0.01, "centimetre": 0.01, "cms": 0.01,
    "m": 1.0, "meter": 1.0, "metre": 1.0, "mtr": 1.0, "mt": 1.0,
    "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
    "in": 0.0254, "inch": 0.0254, "inches": 0.0254,
    "yard": 0.9144, "yd": 0.9144,
    "step": 0.5, "pace": 0.75,
}  # fmt: skip
_UNIT_RE = (
    r"(?:mm|millimet(?:er|re)s?|cms?|centimet(?:er|re)s?|mtrs?|mts?|m|met(?:er|re)s?|ft|foot|"
    r"feet|inch(?:es)?|in|yards?|yds?|steps?|paces?)"
)
_ONES = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
    "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13,
    "fourteen": 14, "fifteen": 15, "sixteen": 16, "seventeen": 17, "eighteen": 18,
    "nineteen": 19,
}  # fmt: skip
_TENS = {
    "twenty": 20, "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60, "seventy": 70,
    "eighty": 80, "ninety": 90,
}  # fmt: skip
_NUMWORD_RE = re.compile(
    r"\b(?:("
    + "|".join(_TENS)
    + r")(?:[\s-]("
    + "|".join(k for k in _ONES if _ONES[k] < 10)
    + r"))?|("
    + "|".join(_ONES)
    + r")|(a\s+hundred|one\s+hundred|hundred))\b"
)
_FRACTIONS = [
    # "a metre and a half" → "1.5 metre"
    (re.compile(rf"\b(?:a|an|one)\s+({_UNIT_RE})\s+and\s+a\s+half\b"), r"1.5 \1"),
    (re.compile(rf"\b(\d+)\s+({_UNIT_RE})\s+and\s+a\s+half\b"), r"\1.5 \2"),
    (re.compile(r"\b(?:a|one)\s+and\s+a\s+half\b"), "1.5"),
    (re.compile(r"\b(\d+)\s+and\s+a\s+half\b"), r"\1.5"),
    (re.compile(rf"\bhalf\s+(?:of\s+)?(?:a|an|one)\s+(?={_UNIT_RE}\b)"), "0.5 "),
    (re.compile(rf"\bhalf\s+(?={_UNIT_RE}\b)"), "0.5 "),
    (re.compile(rf"\b(?:a\s+)?quarter\s+(?:of\s+)?(?:a|an)\s+(?={_UNIT_RE}\b)"), "0.25 "),
    (re.compile(rf"\b(?:a\s+)?couple\s+(?:of\s+)?(?={_UNIT_RE}\b)"), "2 "),
    (re.compile(rf"\b(?:a|an)\s+(?={_UNIT_RE}\b)"), "1 "),
]
_DIST_RE = re.compile(rf"(\d+(?:\.\d+)?)\s*({_UNIT_RE})\b")
_BARE_DIST_RE = re.compile(r"\b(\d+(?:\.\d+)?)\s+(?=(?:away\s+|clear\s+)?(?:from|of)\b)")
_VIP_RE = re.compile(
    r"\b(?:vip|very\s+important\s+person|person|pedestrian|human|guest|visitor|customer|"
    r"patient|passenger|user|participant|subject|target|id)\s*(?:number|num|nr|no|id)?\s*"
    r"#?\s*0*(\d+)\b|#\s*0*(\d+)\b|\bnumber\s+0*(\d+)\b"
)
_TOKEN_RE = re.compile(r"§[dv][0-9.]+§|\d+(?:\.\d+)?|[a-z]+|[.;:!?,]")


@dataclass
class Tok:
    """One token: a word, a number, a distance (m), a VIP id, an object or a person."""

    kind: str  # word | num | dist | vip | obj | person | punct
    text: str
    """Normalised text (plurals folded)."""
    value: float = 0.0
    match: Match | None = None
    raw: str = ""
    """The word as written (people's names are matched on it)."""


def normalise(text: str) -> str:
    """Lower case, plain quotes, contractions expanded, digits for number words."""
    s = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("`", "'")
    s = re.sub(r"(\d),(\d)", r"\1.\2", s)  # "0,5 m"
    s = re.sub(r"[-_/]", " ", s)
    s = re.sub(r"[\"()\[\]]", " ", s)
    for pat, rep in _CONTRACTIONS_RE:
        s = pat.sub(rep, s)

    def numword(m: re.Match[str]) -> str:
        if m.group(1):
            return str(_TENS[m.group(1)] + (_ONES[m.group(2)] if m.group(2) else 0))
        if m.group(3):
            return str(_ONES[m.group(3)])
        return "100"

    s = _NUMWORD_RE.sub(numword, s)
    for pat, rep in _FRACTIONS:
        s = pat.sub(rep, s)
    # Person references before distances: "vip 5 m" is never a distance.
    s = _VIP_RE.sub(lambda m: f" §v{m.group(1) or m.group(2) or m.group(3)}§ ", s)
    s = _DIST_RE.sub(lambda m: f" §d{float(m.group(1)) * _UNITS[_unit_key(m.group(2))]:.4g}§ ", s)
    # "keep 0.5 away from": a bare number before "away from" is in metres.
    s = _BARE_DIST_RE.sub(lambda m: f" §d{float(m.group(1)):.4g}§ ", s)
    return s


def _unit_key(unit: str) -> str:
    if unit in _UNITS:
        return unit
    for suffix in ("es", "s"):
        if unit.endswith(suffix) and unit[: -len(suffix)] in _UNITS:
            return unit[: -len(suffix)]
    return unit


# -- cues ------------------------------------------------------------------------------

GOAL, VIA, SOFT_VIA, AVOID, CONTACT, NEG, FIRST, THEN = (
    "goal", "via", "soft_via", "avoid", "contact", "neg", "first", "then"
)  # fmt: skip
FOLLOW, GUIDE, ALONG, TAKE = "follow", "guide", "along", "take"
ORDER = "order"  # "before" at the start of a clause: it happens after the next clause
WIDE = "wide"
OR = "or"
NEGDEST = "negdest"  # a destination the user ruled out; dropped
_ROLE_KINDS = {GOAL, VIA, SOFT_VIA, AVOID, CONTACT, FOLLOW, GUIDE, ALONG}
# After a distance these words make it a margin: "40 cm from", "1 m clear of".
_DIST_LINKS = {"from", "of", "off", "around", "between", "clear", "distance", "apart", "margin"}
# Prepositions that attach a mention to the one before ("the box next to the sofa").
_MODIFIERS = {
    "in", "inside", "near", "beside", "by", "at", "on", "of", "behind", "under", "opposite",
}  # fmt: skip

_CUES: dict[str, list[str]] = {
    GOAL: [
        "go to", "go", "goto", "going to", "get to", "get", "head to", "head over to",
        "head for", "head towards", "head", "heading", "navigate to", "navigate", "drive to",
        "drive", "move to", "move", "walk to", "walk", "roll to", "come to", "travel to",
        "travel", "proceed to", "proceed", "return to", "return", "back to", "make your way to",
        "make way to", "reach", "arrive at", "arrive", "approach", "find", "end at",
        "end up at", "finish at", "park at", "park by", "park next to", "park near", "park",
        "wait at", "wait by", "wait next to", "wait near", "destination", "to", "towards",
        "toward", "over to", "into", "in front of", "next to", "beside", "up to", "until",
        "run to", "bring me to", "get me to", "take me to", "final stop", "ending at",
    ],
    THEN: [
        "then", "finally", "after that", "afterwards", "afterward", "next", "later",
        "lastly", "at last", "ultimately", "eventually", "at the end", "in the end",
    ],
    FIRST: [
        "first", "firstly", "before that", "beforehand", "first of all", "to begin with",
        "to start", "start by", "start at", "on the way", "on your way", "along the way",
        "en route", "on the route", "prior to that",
    ],
    VIA: [
        "via", "passing by", "passing", "pass by", "pass", "past", "by way of", "going by",
        "go by", "going past", "go past", "go through", "going through", "through", "thru",
        "route through", "routing through", "detour by", "detour via", "detour",
        "pass near", "pass next to", "swing past", "along", "alongside", "by the way of",
        "checkpoint", "drive by", "drive past", "walk by", "walk past", "move past",
        "circle", "loop around", "make a stop at", "make a detour to",
    ],
    SOFT_VIA: [
        "stop at", "stop by", "stopping at", "stopping by", "stop off at", "stop", "visit",
        "visiting", "swing by", "drop by", "call at", "check", "checking", "after",
        "after visiting", "after passing", "pick up", "touch base at",
    ],
    AVOID: [
        "avoid", "avoiding", "avoidance", "stay away from", "keep away from", "away from",
        "stay clear of", "keep clear of", "clear of", "steer clear of", "steering clear of",
        "keep off", "stay off", "off", "keep out of", "stay out of", "out of", "bypass",
        "go around", "around", "circumvent", "dodge", "skirt", "evade", "beware of", "beware",
        "mind", "careful of", "careful around", "careful with", "careful near", "careful",
        "watch out for", "look out for", "too close to", "too close", "too near",
        "closer than", "nearer than", "distance from", "distance to", "distance of",
        "distance between", "margin from", "margin around", "margin", "berth",
        "far from", "apart from", "at least", "between", "stay back from", "keep back from",
        "give space to", "keep your distance", "keep distance",
    ],
    CONTACT: [
        "step on", "step onto", "step over", "stepping on", "walk on", "walk over",
        "walking on", "walk across", "walking over", "tread on", "drive on", "drive over",
        "drive across", "driving on", "driving over", "roll over", "roll on", "rolling over",
        "run over", "run into", "running over", "go over", "go on", "go onto", "go across",
        "cross", "crossing", "touch", "touching", "hit", "hitting", "bump into", "bump",
        "bumping", "crash into", "crashing into", "collide with", "knock", "brush",
        "scrape", "enter", "entering", "trample", "traverse", "traversing", "ride over",
        "ride on", "get on", "get onto", "pass over", "move over", "move onto", "on",
    ],
    NEG: ["not", "no", "never", "without", "nor", "not to", "no need to"],
    FOLLOW: [
        "follow", "following", "stay behind", "walk behind", "go behind", "keep behind",
        "drive behind", "tail", "shadow", "trail", "go after", "come after", "keep up with",
        "keep pace with", "stick with", "stick to", "stay with", "track", "chase", "pursue",
        "stay close to", "keep close to",
    ],
    GUIDE: [
        "guide", "guiding", "lead", "leading", "escort", "escorting", "usher", "conduct",
        "shepherd", "direct",
    ],
    ALONG: ["accompany", "accompanying", "go with", "come with", "walk with", "walk alongside"],
    TAKE: ["take", "bring", "walk", "get", "carry", "deliver", "assist", "help", "show"],
    ORDER: ["before", "prior to"],
    WIDE: ["well", "far", "wide", "safe", "big", "good", "lot", "plenty", "generous", "extra"],
    OR: ["or", "either"],
}  # fmt: skip

# Cue lists that overlap ("walk" is a movement and a take-verb): each word keeps every kind.
_CUE_TABLE: dict[tuple[str, ...], list[str]] = {}
for _kind, _phrases in _CUES.items():
    for _p in _phrases:
        # Keys are folded like the instruction's words ("towards" → "toward").
        _CUE_TABLE.setdefault(tuple(singular(w) for w in _p.split()), []).append(_kind)
_CUE_MAX = max(len(k) for k in _CUE_TABLE)

_DETERMINERS = {
    "the", "a", "an", "my", "that", "this", "those", "these", "your", "our", "his", "her",
    "their", "its", "some", "any", "each", "every", "both", "all",
}  # fmt: skip
_SELF = {"me", "us", "myself", "ourselves", "i"}
_PRONOUNS = {"him", "her", "them", "someone", "somebody", "everyone", "everybody"}
_PERSON_NOUNS = {
    "person", "man", "woman", "lady", "gentleman", "guy", "girl", "boy", "child", "kid",
    "guest", "visitor", "friend", "customer", "patient", "grandma", "grandpa", "mum", "mom",
    "dad", "people", "human", "pedestrian", "vip", "stranger", "resident", "owner",
}  # fmt: skip
# Words that are never the name of a thing on the map: they do not make an unknown
# reference ("go to the left of the sofa", "go to the sofa quickly, please").
_STOP = {
    "please", "now", "quickly", "slowly", "carefully", "safely", "straight", "directly",
    "right", "left", "here", "there", "way", "side", "end", "middle", "centre", "center",
    "front", "back", "corner", "area", "spot", "place", "zone", "region", "room", "floor",
    "edge", "part", "kindly", "robot", "you", "it", "and", "or", "but", "is", "are", "be",
    "can", "could", "would", "will", "shall", "should", "must", "may", "might", "do", "does",
    "did", "i", "we", "want", "need", "like", "let", "us", "me", "in", "on", "at", "of",
    "for", "with", "by", "as", "from", "up", "down", "over", "under", "near", "close",
    "time", "moment", "minute", "again", "also", "too", "very", "so", "just", "only",
    "once", "same", "other", "another", "one", "ones", "thing", "stuff", "object", "item",
    "route", "path", "trip", "while", "when", "if", "what", "which", "who", "where",
    "how", "kitchen", "living", "dining", "bedroom", "hallway", "house", "home", "apartment",
    "flat", "location", "position", "point", "target", "goal", "everything", "anything",
    "nothing", "something", "whole", "entire", "rest", "remaining", "distance", "margin",
    "meter", "metre", "thanks", "thank", "sure", "make", "go", "get", "keep",
    "stay", "ok", "okay", "hey", "hi", "hello", "buddy", "yourself", "lot", "bit",
    "little", "safe", "wide", "well", "far", "clear", "away", "careful", "behind", "after",
    "before", "around", "along", "across", "through", "toward", "towards", "into", "onto",
    "past", "beside", "between", "about", "without", "within", "off", "out", "closely",
    "faithfully", "everywhere", "wherever", "sir", "madam", "them",
}  # fmt: skip


@dataclass
class Clause:
    """A run of tokens between separators, and how it relates to the one before."""

    toks: list[Tok]
    markers: set[str] = field(default_factory=set)


@dataclass
class Mention:
    """An object mention with the role its clause gave it."""

    match: Match
    text: str
    role: str
    margin: float | None
    first: bool
    alternative: bool  # joined to the previous mention by "or"
    seq: float = 0.0
    """Position in the route (textual order, with "X via Y" putting Y before X)."""


@dataclass
class _State:
    """What the clauses so far have found."""

    mentions: list[Mention] = field(default_factory=list)
    persons: list[tuple[str, int | None]] = field(default_factory=list)
    """(text, id), id None for a person the map does not know."""
    unknown: list[tuple[str, str]] = field(default_factory=list)
    """(phrase, role) of references to things not on the map."""
    task_cues: set[str] = field(default_factory=set)
    takes_person: bool = False
    """ "take Robin to ..." (but not "take me to ...")."""
    prev_role: str | None = None
    prev_margin: float | None = None
    seq: float = 0.0
    carry_goal: Mention | None = None
    """The goal whose via points the previous clause listed."""


class RulesBackend:
    """Parse instructions with the rules above, for one semantic map."""

    def __init__(self, smap: SemanticMap) -> None:
        self.smap = smap
        self._people = {tuple(p.name.lower().split()): p.id for p in smap.people if p.name.strip()}

    # -- public ------------------------------------------------------------------------
    def parse(self, text: str) -> PlanSpec:
        """The plan in names for ``text`` (``clarify`` set when it needs an answer)."""
        toks = self._tokens(normalise(text))
        clauses = self._clauses(toks)
        return self._plan(clauses)

    # -- tokens ------------------------------------------------------------------------
    def _tokens(self, s: str) -> list[Tok]:
        raw: list[Tok] = []
        for t in _TOKEN_RE.findall(s):
            if t.startswith("§d"):
                raw.append(Tok("dist", t, float(t[2:-1])))
            elif t.startswith("§v"):
                raw.append(Tok("vip", t, float(t[2:-1])))
            elif t[0].isdigit():
                raw.append(Tok("num", t, float(t)))
            elif t in ".;:!?,":
                raw.append(Tok("punct", t))
            else:
                raw.append(Tok("word", singular(t), raw=t))
        out: list[Tok] = []
        i = 0
        n = len(raw)
        smap = self.smap
        while i < n:
            if raw[i].kind != "word":
                out.append(raw[i])
                i += 1
                continue
            found = False
            for size in range(min(smap.max_phrase, n - i), 0, -1):
                span = raw[i : i + size]
                if any(t.kind != "word" for t in span):
                    continue
                key = tuple(t.text for t in span)
                name = tuple(t.raw for t in span)
                if name in self._people:
                    out.append(Tok("person", " ".join(name), float(self._people[name])))
                    i += size
                    found = True
                    break
                match = smap.lookup(key)
                if match is None and size == 1 and i + 1 < n and raw[i + 1].kind == "word":
                    # "book shelf" for "bookshelf", "arm chair" for "armchair"
                    joined = smap.lookup((key[0] + raw[i + 1].text,))
                    if joined is not None:
                        out.append(Tok("obj", key[0] + " " + raw[i + 1].text, match=joined))
                        i += 2
                        found = True
                        break
                if match is not None:
                    out.append(Tok("obj", " ".join(key), match=match))
                    i += size
                    found = True
                    break
            if not found:
                out.append(raw[i])
                i += 1
        return out

    # -- clauses -----------------------------------------------------------------------
    def _clauses(self, toks: list[Tok]) -> list[list[Clause]]:
        """Sentences of clauses; "before X, Y" is reordered to "Y, X"."""
        sentences: list[list[Clause]] = [[]]
        cur: list[Tok] = []

        def close() -> None:
            if cur:
                sentences[-1].append(Clause(list(cur)))
                cur.clear()

        for t in toks:
            if t.kind == "punct":
                close()
                if t.text != ",":
                    sentences.append([])
            elif t.kind == "word" and t.text in ("and", "but", "while", "plus", "also", "whilst"):
                close()
            else:
                cur.append(t)
        close()
        out = []
        for sent in sentences:
            if not sent:
                continue
            # A clause that is only "first" / "then" lends its marker to the next one.
            merged: list[Clause] = []
            pending: set[str] = set()
            for c in sent:
                kinds = [self._cue_kinds_at(c.toks, 0)]
                if all(t.kind == "word" for t in c.toks) and _only_markers(c.toks):
                    pending |= {k for ks in kinds for k in ks}
                    continue
                c.markers |= pending
                pending = set()
                merged.append(c)
            # "before going to the sofa, stop at the box": the box comes first.
            k = 0
            while k < len(merged) - 1:
                if self._starts_with(merged[k].toks, ORDER):
                    merged[k], merged[k + 1] = merged[k + 1], merged[k]
                    k += 2
                else:
                    k += 1
            out.append(merged)
        return out

    def _cue_kinds_at(self, toks: list[Tok], i: int) -> list[str]:
        kinds, _ = _cue_at(toks, i)
        return kinds

    def _starts_with(self, toks: list[Tok], kind: str) -> bool:
        return bool(toks) and kind in _cue_at(toks, 0)[0]

    # -- plan --------------------------------------------------------------------------
    def _plan(self, sentences: list[list[Clause]]) -> PlanSpec:
        st = _State()
        for sentence in sentences:
            for clause in sentence:
                self._clause(clause, st)
        return self._assemble(st)

    def _clause(self, clause: Clause, st: _State) -> None:
        """Give each mention of one clause its role, margin and order marks."""
        toks = clause.toks
        role: str | None = None
        negated = False
        wide = False
        has_cue = False
        alt = False
        after_verb: str | None = None  # a follow/guide/take verb waiting for its person
        first_dist = next((t.value for t in toks if t.kind == "dist"), None)
        dist: float | None = None
        inherited = False
        mine: list[Mention] = []
        goal_here: Mention | None = None
        i = 0
        while i < len(toks):
            t = toks[i]
            if t.kind in ("vip", "person"):
                st.persons.append((t.text, int(t.value)))
                st.takes_person = st.takes_person or after_verb == TAKE
                after_verb = None
                i += 1
                continue
            if t.kind == "dist":
                dist = t.value
                # "keep 40 cm from", "1 m away from", "half a metre clear of"
                nxt = [x.text for x in toks[i + 1 : i + 3] if x.kind == "word"]
                if nxt and (nxt[0] in _DIST_LINKS or nxt[:2] == ["away", "from"]):
                    role = AVOID
                    has_cue = True
                i += 1
                continue
            if t.kind == "obj":
                assert t.match is not None
                after_verb = None
                if _is_modifier(toks, i):
                    i += 1  # "the fridge in the kitchen": where the fridge is, not a goal
                    continue
                r = role
                margin = dist if dist is not None else first_dist
                if r is None and negated:
                    r = NEGDEST  # ", not the sofa"
                if r is None:
                    if not has_cue and st.prev_role:
                        r = st.prev_role
                        inherited = True
                        if margin is None:
                            margin = st.prev_margin
                    else:
                        r = GOAL
                m = Mention(t.match, t.text, r, margin, FIRST in clause.markers, alt and r == role)
                m.seq = st.seq = st.seq + 1.0
                if inherited and goal_here is None:
                    goal_here = st.carry_goal  # "..., via X and Y": Y is on the same leg
                if r in (VIA, SOFT_VIA) and goal_here is not None:
                    # "go to the box via the armchair": the armchair comes before the box
                    m.seq = goal_here.seq - 0.5 + 0.001 * m.seq
                elif r == GOAL:
                    goal_here = m
                alt = False
                nxt_tok = toks[i + 1] if i + 1 < len(toks) else None
                if (
                    nxt_tok is not None
                    and nxt_tok.kind == "word"
                    and _is_noun(nxt_tok.text)
                    and not _cue_at(toks, i + 1)[0]
                ):
                    # "the kitchen door": a map word inside a name the map does not have
                    st.unknown.append((t.text + " " + nxt_tok.text, r))
                elif r != NEGDEST:
                    mine.append(m)
                i += 1
                continue
            if t.kind != "word":
                i += 1
                continue
            w = t.text
            if w in _SELF:
                i += 1
                continue
            kinds, size = _cue_at(toks, i)
            if not kinds:
                if w in _DETERMINERS or w in _PRONOUNS:
                    phrase = self._unknown_phrase(toks, i)
                    if phrase and (role is not None or after_verb):
                        if (after_verb and after_verb != TAKE) or _is_person_phrase(phrase):
                            st.persons.append((phrase, None))
                        elif after_verb == TAKE:
                            st.persons.append((phrase, None))
                            st.takes_person = True
                        else:
                            st.unknown.append((phrase, role or GOAL))
                        after_verb = None
                    elif w in _PRONOUNS and after_verb and after_verb != TAKE:
                        st.persons.append((w, None))
                        after_verb = None
                elif after_verb and after_verb != TAKE and _is_noun(w):
                    st.persons.append((w, None))  # "follow Sam": a name the map does not know
                    after_verb = None
                i += 1
                continue
            if set(kinds) & _ROLE_KINDS:
                has_cue = True
            if NEG in kinds and not _cancels_negation(toks, i + size):
                negated = True
                if role in (GOAL, VIA, SOFT_VIA):
                    role = NEGDEST  # "go to the fridge, not the sofa"
            wide = wide or WIDE in kinds
            alt = alt or OR in kinds
            if FIRST in kinds:
                for m in mine:
                    m.first = True
                clause.markers.add(FIRST)
            after_verb = None
            for k in (FOLLOW, GUIDE, ALONG, TAKE):
                if k in kinds:
                    if k != TAKE:
                        st.task_cues.add(k)
                    after_verb = k
            new_role = _role_of(kinds)
            if new_role is not None:
                role = AVOID if negated and new_role != AVOID else new_role
            i += size
        if wide:
            for m in mine:
                if m.role == AVOID and m.margin is None:
                    m.margin = WIDE_MARGIN
        st.mentions += mine
        st.carry_goal = goal_here if mine and mine[-1].role in (VIA, SOFT_VIA) else None
        if role is not None and role != NEGDEST:
            st.prev_role = role
            st.prev_margin = first_dist
        elif not inherited and mine:
            st.prev_role = mine[-1].role
            st.prev_margin = mine[-1].margin

    def _unknown_phrase(self, toks: list[Tok], i: int) -> str:
        """The noun phrase after a determiner at ``i`` when no map name is in it."""
        words: list[str] = []
        j = i + 1
        while j < len(toks) and len(words) < 3:
            t = toks[j]
            if t.kind != "word" or _cue_at(toks, j)[0] or t.text in _DETERMINERS:
                break
            words.append(t.text)
            j += 1
        if j < len(toks) and toks[j].kind in ("obj", "person", "vip"):
            return ""  # "the big sofa": the name follows
        nouns = [w for w in words if _is_noun(w) or w in _PERSON_NOUNS]
        return " ".join(words) if nouns else ""

    def _assemble(self, st: _State) -> PlanSpec:
        smap = self.smap
        mentions, persons, unknown = st.mentions, st.persons, st.unknown
        task_cues, takes_person = st.task_cues, st.takes_person
        ids = sorted({p for _, p in persons if p is not None})
        unknown_people = [t for t, p in persons if p is None]
        dests = sorted(
            (m for m in mentions if m.role in (GOAL, VIA, SOFT_VIA, CONTACT)),
            key=lambda m: m.seq,
        )
        goal_ms = [m for m in dests if m.role == GOAL]
        task: Task
        if FOLLOW in task_cues and GUIDE not in task_cues:
            task = "follow"
        elif GUIDE in task_cues or takes_person:
            task = "guide"
        elif ALONG in task_cues:
            task = "guide" if goal_ms else "follow"
        elif ids or unknown_people:
            task = "guide" if goal_ms else "follow"
            if not goal_ms:
                who = _who(smap, ids[0]) if ids else unknown_people[0]
                return PlanSpec(
                    task="follow",
                    vip=ids[0] if ids else None,
                    clarify=f"What should I do with {who}: follow them, or guide them "
                    f"somewhere? Places on the map: {places(smap)}.",
                )
        else:
            task = "goto"

        def ask(question: str) -> PlanSpec:
            return PlanSpec(task=task, vip=ids[0] if len(ids) == 1 else None, clarify=question)

        # Nothing is guessed: unknown names, ambiguous references and alternatives ask.
        for phrase, role in unknown:
            what = {
                AVOID: "Which object should I keep away from",
                VIA: "Which place should I pass",
                SOFT_VIA: "Which place should I stop at",
            }.get(role, "Where should I go")
            return ask(f"I can't find the {phrase} on the map. {what}: {places(smap)}?")
        if task in ("follow", "guide"):
            if len(ids) > 1:
                names = " or ".join(_who(smap, i) for i in ids)
                return ask(f"Which person do you mean: {names}?")
            if not ids:
                verb = "follow" if task == "follow" else "guide"
                if unknown_people and unknown_people[0] not in _PRONOUNS:
                    known = people_list(smap)
                    return ask(
                        f"I don't know {unknown_people[0]!r}. Whom should I {verb}? Give a "
                        "VIP number" + (f" or a name: {known}." if known else ".")
                    )
                return ask(who_question(smap, verb))
        for m in mentions:
            if len(m.match.objects) > 1:
                options = " or ".join(f"the {smap.spoken_name(o)}" for o in m.match.objects)
                return ask(f"Which {m.text} do you mean: {options}?")
        for k, m in enumerate(dests):
            if m.alternative and k > 0:
                a, b = dests[k - 1].match.objects[0], m.match.objects[0]
                return ask(
                    f"Should I go to the {smap.spoken_name(a)} or to the {smap.spoken_name(b)}?"
                )

        goal: str | None = None
        via_ms = list(dests)
        goal_cands = [m for m in goal_ms if not m.first]
        if goal_cands:
            gm = goal_cands[-1]
            goal = gm.match.objects[0]
            via_ms.remove(gm)
        elif dests and dests[-1].role == SOFT_VIA and not dests[-1].first:
            goal = dests[-1].match.objects[0]
            via_ms.pop()
        elif goal_ms:
            gm = goal_ms[-1]
            goal = gm.match.objects[0]
            via_ms.remove(gm)
        via_ms.sort(key=lambda m: not m.first)  # stable: "first" ones lead, order kept
        via = [m.match.objects[0] for m in via_ms]
        constraints = [
            ConstraintSpec(m.match.objects[0], m.margin) for m in mentions if m.role == AVOID
        ]
        if task == "follow":
            goal, via = None, []
        return PlanSpec(
            task=task,
            vip=ids[0] if ids else None,
            goal=goal,
            via=via,
            constraints=constraints,
        )


for _set in (_DETERMINERS, _SELF, _PRONOUNS, _PERSON_NOUNS, _STOP):
    _set |= {singular(w) for w in _set}


def _is_modifier(toks: list[Tok], i: int) -> bool:
    """Whether the object at ``i`` only says where the previous one is."""
    j = i - 1
    while j >= 0 and toks[j].kind == "word" and toks[j].text in _DETERMINERS:
        j -= 1
    if j < 1 or toks[j].kind != "word":
        return False
    if toks[j].text in _MODIFIERS:
        return toks[j - 1].kind == "obj"
    if j >= 2 and (toks[j - 1].text, toks[j].text) in (("next", "to"), ("close", "to")):
        return toks[j - 2].kind == "obj"
    return False


def _cue_at(toks: list[Tok], i: int) -> tuple[list[str], int]:
    """The cue kinds of the longest cue phrase starting at token ``i`` and its length."""
    for size in range(min(_CUE_MAX, len(toks) - i), 0, -1):
        span = toks[i : i + size]
        if any(t.kind != "word" for t in span):
            continue
        kinds = _CUE_TABLE.get(tuple(t.text for t in span))
        if kinds:
            return kinds, size
    return [], 1


def _role_of(kinds: list[str]) -> str | None:
    for k in (AVOID, CONTACT, VIA, SOFT_VIA, GOAL, THEN):
        if k in kinds:
            if k == CONTACT:
                return VIA  # positive contact ("cross the rug"): a place on the way
            return GOAL if k == THEN else k
    return None


def _cancels_negation(toks: list[Tok], j: int) -> bool:
    """ "do not forget to pass the box", "never mind": not a prohibition."""
    nxt = toks[j].text if j < len(toks) and toks[j].kind == "word" else ""
    return nxt in ("forget", "mind", "matter", "only", "problem", "worry")


def _only_markers(toks: list[Tok]) -> bool:
    i = 0
    while i < len(toks):
        kinds, size = _cue_at(toks, i)
        if (not kinds or not set(kinds) <= {FIRST, THEN}) and toks[i].text not in (
            "please",
            "ok",
            "okay",
            "now",
            "so",
        ):
            return False
        i += size
    return True


def _is_noun(w: str) -> bool:
    """Whether ``w`` could name a thing (not a function word, adverb or gerund)."""
    return (
        w not in _STOP
        and w not in _DETERMINERS
        and w not in _SELF
        and not w.endswith(("ly", "ing"))
        and len(w) > 1
    )


def _is_person_phrase(phrase: str) -> bool:
    return any(w in _PERSON_NOUNS for w in phrase.split())


def _who(smap: SemanticMap, vip: int) -> str:
    p = smap.person_by_id(vip)
    return f"{p.name} (VIP {vip})" if p else f"VIP {vip}"
