"""The rules parser's vocabulary: word lists, cue phrases and the patterns that normalise text.

Everything the parser (:mod:`lim2n.llm.rules`) knows about English lives here, so a new
phrasing is usually a new entry in a table, not new parser code. Words are compared after
:func:`~lim2n.llm.semantic_map.singular`, so the tables list each word in one form.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Literal

from lim2n.llm.semantic_map import singular

TokKind = Literal["word", "num", "dist", "vip", "obj", "person", "punct"]
"""A token: a word, a number, a distance (m), a VIP id, a map object, a named person or a
separator."""
CueKind = Literal[
    "goal", "via", "soft_via", "avoid", "contact", "neg", "first", "then",
    "follow", "guide", "along", "take", "order", "wide", "or", "pickup", "exist",
]  # fmt: skip
"""What a cue phrase says. ``order``: "before" opening a clause, which then happens after
the next one; ``wide``: "well", "a safe" (a wide margin); ``or``: alternatives;
``pickup``: "from", "out of" where a person is fetched; ``exist``: "there is" (a thing
that is there, to be avoided unless a later clause says otherwise)."""
Role = Literal["goal", "via", "soft_via", "avoid", "negdest", "pickup", "origin", "topic"]
"""The part a mentioned object plays; ``negdest`` is a destination the user ruled out,
``pickup`` where the person is fetched (never a stop of the route), ``origin`` where a
trip starts ("go from the sofa to ..."), ``topic`` a thing said to be there."""
PersonVerb = Literal["follow", "guide", "along"]
"""Cues that choose the task when a person is named."""
Verb = Literal["follow", "guide", "along", "take"]
"""Verbs that wait for the person after them ("take" chooses no task: "take me to")."""

PERSON_VERBS: tuple[PersonVerb, ...] = ("follow", "guide", "along")
ROLE_CUES: frozenset[CueKind] = frozenset(
    {"goal", "via", "soft_via", "avoid", "contact", "follow", "guide", "along"}
)
"""Cues that give the clause's mentions a role of their own (so they inherit none)."""


def _folded(words: Iterable[str]) -> frozenset[str]:
    """The words and their singulars, as instruction words are folded before lookup."""
    given = set(words)
    return frozenset(given | {singular(w) for w in given})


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
    (r"\bthere'?s\b", "there is"),
    (r"\bwho'?s\b", "who is"),
    (r"'s\b", ""),
    (r"\bt\.?\s?v\.?(?=\s|$|[,;!?])", "tv"),
    (r"\bv\.i\.p\.?", "vip"),
]
CONTRACTIONS_RE = [(re.compile(p), r) for p, r in _CONTRACTIONS]

UNITS = {
    "mm": 0.001, "millimeter": 0.001, "millimetre": 0.001,
    "cm": 0.01, "centimeter": 0.01, "centimetre": 0.01, "cms": 0.01,
    "m": 1.0, "meter": 1.0, "metre": 1.0, "mtr": 1.0, "mt": 1.0,
    "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
    "in": 0.0254, "inch": 0.0254, "inches": 0.0254,
    "yard": 0.9144, "yd": 0.9144,
    "step": 0.5, "pace": 0.75,
}  # fmt: skip
UNIT_RE = (
    r"(?:mm|millimet(?:er|re)s?|cms?|centimet(?:er|re)s?|mtrs?|mts?|m|met(?:er|re)s?|ft|foot|"
    r"feet|inch(?:es)?|in|yards?|yds?|steps?|paces?)"
)
ONES = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
    "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13,
    "fourteen": 14, "fifteen": 15, "sixteen": 16, "seventeen": 17, "eighteen": 18,
    "nineteen": 19,
}  # fmt: skip
TENS = {
    "twenty": 20, "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60, "seventy": 70,
    "eighty": 80, "ninety": 90,
}  # fmt: skip
NUMWORD_RE = re.compile(
    r"\b(?:("
    + "|".join(TENS)
    + r")(?:[\s-]("
    + "|".join(k for k in ONES if ONES[k] < 10)
    + r"))?|("
    + "|".join(ONES)
    + r")|(a\s+hundred|one\s+hundred|hundred))\b"
)
FRACTIONS = [
    # "a metre and a half" → "1.5 metre"
    (re.compile(rf"\b(?:a|an|one)\s+({UNIT_RE})\s+and\s+a\s+half\b"), r"1.5 \1"),
    (re.compile(rf"\b(\d+)\s+({UNIT_RE})\s+and\s+a\s+half\b"), r"\1.5 \2"),
    (re.compile(r"\b(?:a|one)\s+and\s+a\s+half\b"), "1.5"),
    (re.compile(r"\b(\d+)\s+and\s+a\s+half\b"), r"\1.5"),
    (re.compile(rf"\bhalf\s+(?:of\s+)?(?:a|an|one)\s+(?={UNIT_RE}\b)"), "0.5 "),
    (re.compile(rf"\bhalf\s+(?={UNIT_RE}\b)"), "0.5 "),
    (re.compile(rf"\b(?:a\s+)?quarter\s+(?:of\s+)?(?:a|an)\s+(?={UNIT_RE}\b)"), "0.25 "),
    (re.compile(rf"\b(?:a\s+)?couple\s+(?:of\s+)?(?={UNIT_RE}\b)"), "2 "),
    (re.compile(rf"\b(?:a|an)\s+(?={UNIT_RE}\b)"), "1 "),
]
NUMBER = r"(?:\d+(?:\.\d+)?|\.\d+)(?:e[+-]?\d+)?"
"""A number as written: "40", "0.5", ".5", "1e-3"."""
NOT_A_NUMBER = r"nan|inf(?:inity)?"
"""Words a program writes for a float that is no distance; read so they are asked about,
not dropped."""
SIGN = r"(?:(minus|negative)\s+)?"
"""A sign before a distance ("-30 cm" is normalised to "minus 30 cm")."""
MINUS_RE = re.compile(r"(?<![\w.])[-\u2212](?=\.?\d)")
"""A minus sign that starts a number (not the hyphen of "VIP-05" or "30-40")."""
SEPARATOR_RE = re.compile(r"(?<!\de)-|[_/]")
"""Hyphens, underscores and slashes between words (not the minus of an exponent, 1e-3)."""
_MARGIN_LINK = r"(?:away\s+(?:from|of)|clear\s+of|from)\b"
"""What follows a bare number that is a distance: "0.5 from", "0.5 away from"."""
MALFORMED_RE = re.compile(
    rf"(?<![\w.])\d*(?:\.\d+){{2,}}\.?(?:\s*{UNIT_RE}\b|(?=\s+{_MARGIN_LINK}))"
)
"""A number with several decimal points where a distance goes ("1.2.3 m", "keep 1.2.3
from"): an unreadable distance, so the parser asks what was meant instead of finding a
distance in part of it."""
# A number is read whole or not at all: "x5 m" is no distance.
DIST_RE = re.compile(rf"(?<![\w.]){SIGN}({NUMBER}|{NOT_A_NUMBER})\s*({UNIT_RE})\b")
# "keep 0.5 away from", "0.5 from": a bare number is metres there, but "one of the chairs"
# holds no distance; "nan" and "inf" only after "keep" or "stay" ("Nan" may be a person).
BARE_DIST_RE = re.compile(
    rf"(?<![\w.]){SIGN}({NUMBER}|(?<=keep |stay )(?:{NOT_A_NUMBER}))\s+"
    r"(?=away\s+(?:from|of)\b|clear\s+of\b)"
)
_KEEPING = "".join(
    f"(?<={w} )|" for w in ("keep", "stay", "remain", "least", "keeping", "staying", "about")
)[:-1]
BARE_FROM_RE = re.compile(
    rf"(?:{_KEEPING})\s*{SIGN}({NUMBER}|(?<=keep |stay )(?:{NOT_A_NUMBER}))\s+(?=from\b)"
)
"""A bare number before "from" is metres only after "keep", "stay", "at least" ...:
"chair 1 from the table" names a chair."""
VIP_RE = re.compile(
    r"\b(?:vip|very\s+important\s+person|person|pedestrian|human|guest|visitor|customer|"
    r"patient|passenger|user|participant|subject|target|id)\s*(?:number|num|nr|no|id)?\s*"
    r"#?\s*0*(\d+)\b|#\s*0*(\d+)\b|\bnumber\s+0*(\d+)\b"
)
TOKEN_RE = re.compile(r"§[dv][^§\s]+§|\d+(?:\.\d+)?|[a-z]+|[.;:!?,]")
"""Tokens of a normalised instruction: a distance (``§d0.4§``, also ``§dnan§``, ``§d-0.3§``,
``§d1e+21§``: every value is read, and out-of-range ones are asked about), a VIP id
(``§v5§``), a number, a word or a separator."""


# -- cues ------------------------------------------------------------------------------

CUES: dict[CueKind, list[str]] = {
    "goal": [
        "go to", "go", "goto", "going to", "get to", "get", "head to", "head over to",
        "head for", "head towards", "head", "heading", "navigate to", "navigate", "drive to",
        "drive", "move to", "move", "walk to", "walk", "roll to", "come to", "travel to",
        "travel", "proceed to", "proceed", "return to", "return", "back to", "make your way to",
        "make way to", "relocate to", "relocate", "reach", "arrive at", "arrive", "approach",
        "find", "end at",
        "end up at", "finish at", "park at", "park by", "park next to", "park near", "park",
        "wait at", "wait by", "wait next to", "wait near", "destination", "to", "towards",
        "toward", "over to", "into", "in front of", "next to", "beside", "up to", "until",
        "run to", "bring me to", "get me to", "take me to", "final stop", "ending at",
        "off at", "drop off at", "drop at", "leave at",
    ],
    "then": [
        "then", "finally", "after that", "afterwards", "afterward", "next", "later",
        "lastly", "at last", "ultimately", "eventually", "at the end", "in the end",
    ],
    "first": [
        "first", "firstly", "before that", "beforehand", "first of all", "to begin with",
        "to start", "start by", "start at", "on the way", "on your way", "along the way",
        "en route", "on the route", "prior to that", "on the way there", "on your way there",
        "on my way", "on our way", "on its way", "on the way back", "on your way back",
    ],
    "via": [
        "via", "passing by", "passing", "pass by", "pass", "past", "by way of", "going by",
        "go by", "going past", "go past", "go through", "going through", "through", "thru",
        "route through", "routing through", "detour by", "detour via", "detour",
        "pass near", "pass next to", "swing past", "along", "alongside", "by the way of",
        "checkpoint", "drive by", "drive past", "walk by", "walk past", "move past",
        "circle", "loop around", "make a stop at", "make a detour to",
    ],
    "soft_via": [
        "stop at", "stop by", "stopping at", "stopping by", "stop off at", "stop", "visit",
        "visiting", "swing by", "drop by", "call at", "check", "checking", "after",
        "after visiting", "after passing", "pick up", "touch base at",
    ],
    "avoid": [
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
    "contact": [
        "step on", "step onto", "step over", "stepping on", "walk on", "walk over",
        "walking on", "walk across", "walking over", "tread on", "drive on", "drive over",
        "drive across", "driving on", "driving over", "roll over", "roll on", "rolling over",
        "run over", "run into", "running over", "go over", "go on", "go onto", "go across",
        "cross", "crossing", "touch", "touching", "hit", "hitting", "bump into", "bump",
        "bumping", "crash into", "crashing into", "collide with", "knock", "brush",
        "scrape", "enter", "entering", "trample", "traverse", "traversing", "ride over",
        "ride on", "get on", "get onto", "pass over", "move over", "move onto", "on",
    ],
    "neg": ["not", "no", "never", "without", "nor", "not to", "no need to"],
    "follow": [
        "follow", "following", "stay behind", "walk behind", "go behind", "keep behind",
        "drive behind", "tail", "shadow", "trail", "go after", "come after", "keep up with",
        "keep pace with", "stick with", "stick to", "stay with", "track", "chase", "pursue",
        "stay close to", "keep close to", "come along behind", "walk along behind",
        "go along behind", "come behind", "follow behind", "walk after", "tag along behind",
    ],
    "guide": [
        "guide", "guiding", "lead", "leading", "escort", "escorting", "usher", "conduct",
        "shepherd", "direct",
    ],
    "along": ["accompany", "accompanying", "go with", "come with", "walk with", "walk alongside"],
    "take": [
        "take", "bring", "walk", "get", "carry", "deliver", "assist", "help", "show", "meet",
        "pick up", "collect", "fetch",
    ],
    "pickup": [
        "from", "out of", "who is at", "who is by", "who is near", "who is on", "who is in",
        "who is next to", "who is beside", "who is sitting at", "who is sitting on",
        "who is sitting by", "who is standing at", "who is standing by", "who is standing near",
        "who is waiting at", "who is waiting by", "who is waiting near", "who sits at",
        "who sits on", "who waits at", "who waits by", "who stands at", "who stands by",
    ],
    "exist": [
        "there is", "there are", "there was", "there were", "there will be", "there may be",
        "there might be", "there seems to be", "there could be",
    ],
    "order": ["before", "prior to"],
    "wide": ["well", "far", "wide", "safe", "big", "good", "lot", "plenty", "generous", "extra"],
    "or": ["or", "either"],
}  # fmt: skip

# Cue lists that overlap ("walk" is a movement and a take-verb): each word keeps every kind.
CUE_TABLE: dict[tuple[str, ...], list[CueKind]] = {}
for _kind, _phrases in CUES.items():
    for _p in _phrases:
        # Keys are folded like the instruction's words ("towards" → "toward").
        CUE_TABLE.setdefault(tuple(singular(w) for w in _p.split()), []).append(_kind)
CUE_MAX = max(len(k) for k in CUE_TABLE)


# -- word classes ----------------------------------------------------------------------

# After a distance these words make it a margin: "40 cm from", "1 m clear of".
DIST_LINKS = frozenset(
    {"from", "of", "off", "around", "between", "clear", "distance", "apart", "margin"}
)
# Prepositions that attach a mention to the one before ("the box next to the sofa").
MODIFIERS = frozenset({
    "in", "inside", "near", "beside", "by", "at", "on", "of", "behind", "under", "opposite",
})  # fmt: skip
MODIFIER_PAIRS = frozenset({("next", "to"), ("close", "to")})
"""Two-word prepositions that do the same."""
CLAUSE_BREAKS = frozenset({"and", "but", "while", "plus", "also", "whilst"})
"""Conjunctions that end a clause, like a comma."""
NOT_A_BAN = frozenset({"forget", "mind", "matter", "only", "problem", "worry"})
"""Words after a negation that make it no prohibition ("do not forget to pass the box")."""
MARKER_FILLERS = frozenset({"please", "ok", "okay", "now", "so"})
PICKUP_PREPS = frozenset({"at", "by", "near", "beside", "on", "in", "from"})
"""Right after the person, these say where the person is: "meet Taylor at the table"."""
PICKUP_FILLERS = frozenset({
    "who", "is", "sitting", "standing", "waiting", "seated", "currently", "right", "now",
    "over", "there", "sits", "stands", "waits", "still", "probably",
})  # fmt: skip
"""Words between the person and that preposition ("Jamie, who is sitting at ...")."""
NOT_A_PERSON = frozenset({
    "closer", "nearer", "further", "farther", "ready", "lost", "started", "done", "rid",
    "together", "inside", "outside", "upstairs", "downstairs", "forward", "forwards", "ahead",
    "going", "moving", "lower", "higher", "faster", "slower",
})  # fmt: skip
"""Words after "get", "walk", "take" that are no name of a person ("get closer to")."""
WAY_CUES = frozenset({
    ("on", "the", "way"), ("on", "your", "way"), ("on", "my", "way"), ("on", "our", "way"),
    ("on", "its", "way"), ("on", "the", "way", "back"), ("on", "your", "way", "back"),
    ("along", "the", "way"), ("en", "route"), ("on", "the", "route"),
})  # fmt: skip
"""Cues of "first" that may name the trip's end: "on your way to the daybed, stop by the
ottoman" (the daybed is the goal, the ottoman a stop before it)."""
WAY_TO = (("to",), ("toward",), ("into",), ("back", "to"), ("over", "to"))
"""After one of ``WAY_CUES``, the words that say the goal follows."""
GIVE_VERBS = frozenset({"give", "giving", "gave", "leave", "leaving", "allow", "allowing"})
"""Verbs of "give the plant a wide berth", "leave the lamp plenty of room"."""
BERTH_NOUNS = frozenset({
    "berth", "space", "room", "clearance", "margin", "distance", "buffer", "gap",
})  # fmt: skip
"""What is given to a thing to keep away from it: "a wide berth", "some space"."""
BERTH_FILLERS = frozenset({
    "a", "an", "some", "plenty", "lot", "of", "enough", "more", "extra", "wide", "wider",
    "widest", "big", "good", "safe", "generous", "large", "decent", "healthy", "at", "least",
})  # fmt: skip
"""Words between the verb or the thing and ``BERTH_NOUNS`` ("a good wide berth")."""
WIDE_BERTH = frozenset({
    "plenty", "lot", "extra", "wide", "wider", "widest", "big", "good", "safe", "generous",
    "large", "decent", "healthy",
})  # fmt: skip
"""Of ``BERTH_FILLERS``, those that ask for a wide margin ("a wide berth", "plenty of room")."""
FINAL_STOPS = frozenset({"stop at", "stop by", "stop off at", "stop"})
"""Cues after which a place is where the trip stops, so a room named before it is only
passed: "head into the bedroom and stop at the wardrobe" (not "stopping at", "visit")."""
THING_PRONOUNS = frozenset({"it", "that", "this"})
SUBJECT_PRONOUNS = frozenset({"he", "she", "they"})
"""A person named before, as the subject of a new clause ("he is at the desk")."""
"""Words that refer back to the last thing mentioned ("there is a spill, avoid it")."""
"""Words a clause of only "first" / "then" may also hold ("ok, then")."""

DETERMINERS = _folded({
    "the", "a", "an", "my", "that", "this", "those", "these", "your", "our", "his", "her",
    "their", "its", "some", "any", "each", "every", "both", "all",
})  # fmt: skip
SELF = _folded({"me", "us", "myself", "ourselves", "i"})
PRONOUNS = _folded({"him", "her", "them", "someone", "somebody", "everyone", "everybody"})
PERSON_NOUNS = _folded({
    "person", "man", "woman", "lady", "gentleman", "guy", "girl", "boy", "child", "kid",
    "guest", "visitor", "friend", "customer", "patient", "grandma", "grandpa", "mum", "mom",
    "dad", "people", "human", "pedestrian", "vip", "stranger", "resident", "owner",
})  # fmt: skip
# Words that are never the name of a thing on the map: they do not make an unknown
# reference ("go to the left of the sofa", "go to the sofa quickly, please").
STOP = _folded({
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
})  # fmt: skip


# -- references to the user's drawing --------------------------------------------------

DRAW_VERBS = frozenset({
    "circled", "encircled", "ringed", "looped", "lassoed", "drew", "drawn", "marked",
    "sketched", "outlined", "highlighted", "scribbled", "traced", "shaded", "boxed",
    "hatched", "doodled", "coloured", "colored",
})  # fmt: skip
"""What the user did on the map, as said of a thing: "the area I circled", "the circled
area", "the spot marked on the map". All but "drew" are also participles."""
DRAW_NOUNS = _folded({
    "sketch", "drawing", "doodle", "scribble", "circle", "loop", "outline", "lasso",
})  # fmt: skip
"""Names of the drawing itself: "the sketch", "my drawing", "the red circle"."""
DRAW_SUBJECTS = frozenset({"i", "you", "we"})
"""Who drew: "the area I circled", "the spot you marked"."""
DRAW_RELATIVES = frozenset({"that", "which"})
"""Between the thing and who drew it: "the area that I circled"."""
DRAW_WHAT = frozenset({"what", "whatever", "where", "wherever", "everything", "anything"})
"""A drawing named by what was done: "avoid what I drew", "keep off where I marked"."""
DRAW_AUX = frozenset({
    "have", "ve", "had", "d", "has", "is", "was", "are", "were", "been", "just", "already",
    "previously", "also",
})  # fmt: skip
"""Words between who drew and the verb: "the area I have just circled", "what is marked"."""
DRAW_PARTICLES = frozenset({"out", "off", "up", "in", "over", "round", "around"})
"""A particle of the drawing verb: "the area I marked off", "the bit I coloured in"."""
DRAW_MARKS = _folded({"line", "ring", "border", "cross", "mark", "shape"})
"""What was drawn round a thing, besides the drawing nouns: "the spot I drew a line round"."""
DRAW_TAIL_PREPS = frozenset({"on", "in", "onto", "round", "around", "over", "with", "by"})
DRAW_TAIL_OBJECTS = _folded({
    "map", "screen", "plan", "sketch", "drawing", "picture", "it", "them", "red", "blue",
    "green", "black", "pen", "finger", "hand", "me", "you",
})  # fmt: skip
"""After one of ``DRAW_TAIL_PREPS``, what still belongs to the drawing: "on the map",
"round it", "in red", "by hand"."""
DRAW_TAIL_ADVERBS = frozenset({"earlier", "just", "now", "already", "previously", "here"})
"""After the verb: "the area I circled earlier", "what I drew just now"."""
DRAW_PLACE_NOUNS = frozenset({
    "area", "spot", "place", "zone", "region", "part", "bit", "corner", "edge", "side",
    "thing", "stuff", "one",
})  # fmt: skip
"""Words of ``STOP`` that may still open a drawing reference with no determiner ("avoid
area I circled")."""
DRAWING_WORD_RE = re.compile(
    r"\b(?:" + "|".join(sorted(DRAW_VERBS)) + r"|sketch(?:es)?|drawings?|doodles?|"
    r"scribbles?|circles?|loops?|outlines?|lassos?)\b"
)
"""A word of a drawing reference somewhere in a text (a quick test before any parsing)."""
