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
   negation turning a movement cue into avoidance ("don't step on", "never go near");
   the pick-up place of the person ("from", "out of", "meet Taylor at", "who is at"),
   never a stop of the route; "then" after a via point is the next via point of that leg;
   "there is a spill" (or a new sentence naming a thing without a cue) is a thing to keep
   off unless a later "it" gives it another role ("..., avoid it"); "on your way to X"
   makes X the trip's end (what else is visited comes before it, and a negation before it
   ends there); "give X a wide berth (of 50 cm)" keeps away from X; a room before a final
   "stop at X" is passed on the way to X; a distance that names its object ("within 40 cm
   of the table") is no margin of an object said before it.
5. *Task*: follow / guide / goto from the verbs and whether a person is named.

:meth:`RulesBackend.explain` lists which words gave which role (``lim2n parse --explain``).

Anything it cannot pin down — a name not on the map, a reference matching several
objects, alternatives ("the sofa or the armchair"), a missing person or destination —
becomes a clarification question that names the candidates.

The words it knows are in :mod:`lim2n.llm.words` and its questions in
:mod:`lim2n.llm.clarify`; here is only how they are read.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from lim2n.llm import clarify
from lim2n.llm.interpreter import MAX_MARGIN, ConstraintSpec, PlanSpec, Task
from lim2n.llm.semantic_map import Match, SemanticMap, singular
from lim2n.llm.words import (
    BARE_DIST_RE,
    BARE_FROM_RE,
    BERTH_FILLERS,
    BERTH_NOUNS,
    CLAUSE_BREAKS,
    CONTRACTIONS_RE,
    CUE_MAX,
    CUE_TABLE,
    DETERMINERS,
    DIST_LINKS,
    DIST_RE,
    DRAW_AUX,
    DRAW_MARKS,
    DRAW_NOUNS,
    DRAW_PARTICLES,
    DRAW_PLACE_NOUNS,
    DRAW_RELATIVES,
    DRAW_SUBJECTS,
    DRAW_TAIL_ADVERBS,
    DRAW_TAIL_OBJECTS,
    DRAW_TAIL_PREPS,
    DRAW_VERBS,
    DRAW_WHAT,
    DRAWING_WORD_RE,
    FINAL_STOPS,
    FRACTIONS,
    GIVE_VERBS,
    MALFORMED_RE,
    MARKER_FILLERS,
    MINUS_RE,
    MODIFIER_PAIRS,
    MODIFIERS,
    NOT_A_BAN,
    NOT_A_PERSON,
    NUMWORD_RE,
    ONES,
    PERSON_NOUNS,
    PERSON_VERBS,
    PICKUP_FILLERS,
    PICKUP_PREPS,
    PRONOUNS,
    ROLE_CUES,
    SELF,
    SEPARATOR_RE,
    STOP,
    SUBJECT_PRONOUNS,
    TENS,
    THING_PRONOUNS,
    TOKEN_RE,
    UNITS,
    VIP_RE,
    WAY_CUES,
    WAY_TO,
    WIDE_BERTH,
    CueKind,
    PersonVerb,
    Role,
    TokKind,
    Verb,
)

if TYPE_CHECKING:
    from lim2n.envs.static_map import StaticMap

WIDE_MARGIN = 0.6
"""Margin in m for "keep well away from", "a safe distance", "a wide berth"."""

# The role a cue gives the mentions after it, strongest cue first: a clause that says
# "avoid" and "go" is about avoiding; touching something you are told to ("cross the rug")
# makes it a place on the way, and "then" makes it the next destination.
_CUE_ROLES: dict[CueKind, Role] = {
    "avoid": "avoid",
    "contact": "via",
    "via": "via",
    "soft_via": "soft_via",
    "goal": "goal",
    "then": "goal",
}

# -- normalisation ---------------------------------------------------------------------


@dataclass
class Tok:
    """One token: a word, a number, a distance (m), a VIP id, an object or a person."""

    kind: TokKind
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
    s = MINUS_RE.sub(" minus ", s)  # "-30 cm" is minus 30 cm, not 30 cm
    s = SEPARATOR_RE.sub(" ", s)
    s = re.sub(r"[\"()\[\]]", " ", s)
    for pat, rep in CONTRACTIONS_RE:
        s = pat.sub(rep, s)

    def numword(m: re.Match[str]) -> str:
        if m.group(1):
            return str(TENS[m.group(1)] + (ONES[m.group(2)] if m.group(2) else 0))
        if m.group(3):
            return str(ONES[m.group(3)])
        return "100"

    s = NUMWORD_RE.sub(numword, s)
    for pat, rep in FRACTIONS:
        s = pat.sub(rep, s)
    # Person references before distances: "vip 5 m" is never a distance.
    s = VIP_RE.sub(lambda m: f" §v{m.group(1) or m.group(2) or m.group(3)}§ ", s)
    s = MALFORMED_RE.sub(" §dnan§ ", s)
    s = DIST_RE.sub(lambda m: _dist_token(m.group(1), m.group(2), m.group(3)), s)
    # "keep 0.5 away from": a bare number before "away from" is in metres.
    s = BARE_DIST_RE.sub(lambda m: _dist_token(m.group(1), m.group(2), "m"), s)
    s = BARE_FROM_RE.sub(lambda m: _dist_token(m.group(1), m.group(2), "m"), s)
    return s


def _dist_token(sign: str | None, number: str, unit: str) -> str:
    """The token of a distance in metres. Every value is kept, NaN, infinite, negative and
    huge ones too (a float of any number of digits is at worst infinite), so the parser can
    ask about it instead of dropping it."""
    value = float(number) * UNITS[_unit_key(unit)] * (-1.0 if sign else 1.0)
    return f" §d{value + 0.0:.4g}§ "  # + 0.0: "minus 0 cm" is 0, not -0


def _unit_key(unit: str) -> str:
    if unit in UNITS:
        return unit
    for suffix in ("es", "s"):
        if unit.endswith(suffix) and unit[: -len(suffix)] in UNITS:
            return unit[: -len(suffix)]
    return unit


# -- what the parser keeps -------------------------------------------------------------


@dataclass
class Clause:
    """A run of tokens between separators, and how it relates to the one before."""

    toks: list[Tok]
    markers: set[CueKind] = field(default_factory=set)


@dataclass
class Mention:
    """An object mention with the role its clause gave it."""

    match: Match
    text: str
    role: Role
    margin: float | None
    first: bool
    alternative: bool  # joined to the previous mention by "or"
    seq: float = 0.0
    """Position in the route (textual order, with "X via Y" putting Y before X)."""
    cue: str = ""
    """The words that gave the role (for :meth:`RulesBackend.explain`)."""
    final: bool = False
    """The goal of "on your way to X": the trip's end, whatever else is visited."""


@dataclass(frozen=True)
class RoleEvidence:
    """One line of an explanation: which words gave which role, and the map name."""

    role: str
    """goal, via, pickup, avoid, start, person or task."""
    words: str
    name: str | None
    margin: float | None = None


_NOT_INHERITED: frozenset[Role] = frozenset({"pickup", "origin", "topic", "negdest"})
"""Roles a clause without a cue of its own does not continue ("..., and the sofa")."""


@dataclass
class _State:
    """What the clauses so far have found."""

    mentions: list[Mention] = field(default_factory=list)
    persons: list[tuple[str, int | None]] = field(default_factory=list)
    """(text, id), id None for a person the map does not know."""
    unknown: list[tuple[str, Role]] = field(default_factory=list)
    """(phrase, role) of references to things not on the map."""
    task_cues: set[PersonVerb] = field(default_factory=set)
    takes_person: bool = False
    """ "take Robin to ..." (but not "take me to ...")."""
    prev_role: Role | None = None
    prev_margin: float | None = None
    seq: float = 0.0
    carry_goal: Mention | None = None
    """The goal whose via points the previous clause listed."""
    said: list[float] = field(default_factory=list)
    """Every distance the instruction gives, in m: each must end up a margin or be asked
    about."""
    prev_cue: str = ""
    last_thing: Mention | None = None
    """The last object mentioned: what "it" refers to."""
    person_words: list[tuple[str, str]] = field(default_factory=list)
    """(words, person) for the explanation."""
    task_words: list[str] = field(default_factory=list)
    goal_mention: Mention | None = None
    drawings: list[str] = field(default_factory=list)
    """The words of each reference to the user's drawing in a keep-away role ("avoid the
    area I circled"): no constraint of the text, the sketch's loops say where."""


@dataclass
class _Scan:
    """Where the reading of one clause stands, token by token."""

    clause: Clause
    first_dist: float | None
    """The clause's first distance: what the next clause's mentions may inherit."""
    back_dist: float | None = None
    """The clause's first distance that does not name its own object ("40 cm from the
    table" does): the margin of mentions before any distance ("avoid the sofa by 40 cm")."""
    way_goal: bool = False
    """ "on your way to": the next destination is the trip's end."""
    skip: tuple[int, int] = (0, 0)
    """Token range of a "give X a wide berth" phrase already read (only "wide" counts)."""
    referred: list[Mention] = field(default_factory=list)
    """Things said to be there that an "it" of this clause gave their role ("there is a
    box, keep well away from it"): a wide margin of the clause is theirs too."""
    role: Role | None = None
    """The role the cues so far give the next mention."""
    negated: bool = False
    wide: bool = False
    """ "well away", "a safe distance": avoided mentions without a distance get a wide one."""
    has_cue: bool = False
    """A role cue was read, so the mentions do not continue the previous clause."""
    alt: bool = False
    """An "or" waits for the mention it joins to the previous one."""
    after_verb: Verb | None = None
    """A follow/guide/take verb waiting for its person."""
    dist: float | None = None
    inherited: bool = False
    """A mention took its role from the previous clause ("..., and the sofa")."""
    mine: list[Mention] = field(default_factory=list)
    goal_here: Mention | None = None
    cue_text: str = ""
    """The words of the cue that set ``role``."""
    after_person: bool = False
    """The last reference was a person: "at", "by", ... say where they are."""
    person_end: int = 0
    """Where the words of a person phrase ("the old man") end."""
    exist: bool = False
    """ "there is ...": the first mention is a thing there, the others say where it is."""
    new_sentence: bool = False
    """The clause opens a sentence after the first: a mention with no cue before it is a
    thing talked about ("Someone left a rug on the floor"), not the next destination."""
    drawing_words: bool = False
    """The clause has a word of a drawing reference ("circled", "sketch"), so it may have
    one."""


class RulesBackend:
    """Parse instructions with the rules above, for one semantic map."""

    def __init__(self, smap: SemanticMap) -> None:
        self.smap = smap
        self._people = {tuple(p.name.lower().split()): p.id for p in smap.people if p.name.strip()}

    # -- public ------------------------------------------------------------------------
    def parse(self, text: str) -> PlanSpec:
        """The plan in names for ``text`` (``clarify`` set when it needs an answer)."""
        return self._read(text)[0]

    def explain(self, text: str) -> list[RoleEvidence]:
        """Which words of ``text`` gave which role, in the order said: the task, the
        person, the pick-up place, the goal, the via points and what to keep away from."""
        spec, st = self._read(text)
        out = [RoleEvidence("task", " ".join(st.task_words), spec.task)]
        for words, who in st.person_words:
            out.append(RoleEvidence("person", words, who))
        for m in st.mentions:
            role = {"soft_via": "via", "goal": "via", "origin": "start"}.get(m.role, m.role)
            if m is st.goal_mention:
                role = "goal"
            name = m.match.objects[0] if len(m.match.objects) == 1 else None
            words = f"{m.cue} {m.text}".strip() + (")" if m.cue.endswith("(=") else "")
            margin = m.margin if m.role == "avoid" else None
            out.append(RoleEvidence(role, words, name, margin))
        for words in st.drawings:
            out.append(RoleEvidence("avoid", f"{words} (= the drawing)", None))
        return out

    def refers_to_drawing(self, text: str) -> bool:
        """Whether ``text`` keeps away from something the user drew ("avoid the area I
        circled"): the parse gives that no constraint, the sketch has to."""
        return bool(self._read(text)[1].drawings)

    def _read(self, text: str) -> tuple[PlanSpec, _State]:
        toks = self._tokens(normalise(text))
        clauses = self._clauses(toks)
        st = _State()
        for n, sentence in enumerate(clauses):
            for k, clause in enumerate(sentence):
                self._clause(clause, st, new_sentence=n > 0 and k == 0)
        return self._assemble(st), st

    # -- tokens ------------------------------------------------------------------------
    def _tokens(self, s: str) -> list[Tok]:
        raw: list[Tok] = []
        for t in TOKEN_RE.findall(s):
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
                # A number may be part of a name ("chair 1"), never its start.
                if any(t.kind not in ("word", "num") for t in span[1:]):
                    continue
                key = tuple(t.text for t in span)
                name = tuple(t.raw for t in span)
                if name in self._people:
                    out.append(Tok("person", " ".join(name), float(self._people[name])))
                    i += size
                    found = True
                    break
                match = smap.lookup(key)
                if match is not None and smap.correct(key[0]) and _cue_at(raw, i)[0]:
                    # "closer than" is a cue, not a misspelt "closet"
                    match = None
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
            elif t.kind == "word" and t.text in CLAUSE_BREAKS:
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
            pending: set[CueKind] = set()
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
                if self._starts_with(merged[k].toks, "order"):
                    merged[k], merged[k + 1] = merged[k + 1], merged[k]
                    k += 2
                else:
                    k += 1
            out.append(merged)
        return out

    def _cue_kinds_at(self, toks: list[Tok], i: int) -> list[CueKind]:
        kinds, _ = _cue_at(toks, i)
        return kinds

    def _starts_with(self, toks: list[Tok], kind: CueKind) -> bool:
        return bool(toks) and kind in _cue_at(toks, 0)[0]

    # -- roles: one clause, token by token ---------------------------------------------
    def _clause(self, clause: Clause, st: _State, new_sentence: bool = False) -> None:
        """Give each mention of one clause its role, margin and order marks."""
        toks = clause.toks
        scan = _Scan(clause, first_dist=next((t.value for t in toks if t.kind == "dist"), None))
        scan.back_dist = next(
            (t.value for k, t in enumerate(toks) if t.kind == "dist" and not _names_own(toks, k)),
            None,
        )
        scan.new_sentence = new_sentence
        scan.drawing_words = any(
            t.kind == "word" and (t.text in DRAW_VERBS or t.text in DRAW_NOUNS) for t in toks
        )
        st.said += [t.value for t in toks if t.kind == "dist"]
        i = 0
        while i < len(toks):
            i += self._token(toks, i, scan, st)
        self._end_clause(scan, st)

    def _token(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> int:
        """Read the token at ``i``; how many tokens it took."""
        kind = toks[i].kind
        if kind in ("vip", "person"):
            return self._person(toks[i], scan, st)
        if kind == "dist":
            return self._distance(toks, i, scan)
        if kind == "obj":
            return self._object(toks, i, scan, st)
        if kind == "word":
            return self._word(toks, i, scan, st)
        return 1  # a bare number says nothing on its own

    def _person(self, t: Tok, scan: _Scan, st: _State) -> int:
        """A person on the map, by VIP id or name: the one the last verb was waiting for."""
        st.persons.append((t.text, _vip_id(t.value)))
        said = t.raw or t.text if t.kind == "person" else f"vip {_vip_id(t.value)}"
        st.person_words.append((said, f"VIP {_vip_id(t.value)}"))
        st.takes_person = st.takes_person or scan.after_verb == "take"
        scan.after_verb = None
        scan.after_person = True
        return 1

    def _distance(self, toks: list[Tok], i: int, scan: _Scan) -> int:
        """A distance: the margin of the next mentions, and a cue to avoid when it is
        "40 cm from", "1 m away from", "half a metre clear of"."""
        scan.dist = toks[i].value
        nxt = [x.text for x in toks[i + 1 : i + 3] if x.kind == "word"]
        if nxt and (nxt[0] in DIST_LINKS or nxt[:2] == ["away", "from"]):
            scan.role = "avoid"
            scan.has_cue = True
            link = "away from" if nxt[:2] == ["away", "from"] else nxt[0]
            scan.cue_text = f"{toks[i].value:g} m {link}"
        return 1

    def _object(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> int:
        """A map object: a mention with the role the cues before it give."""
        t = toks[i]
        assert t.match is not None
        scan.after_verb = None
        scan.after_person = False
        if _is_modifier(toks, i):
            return 1  # "the fridge in the kitchen": where the fridge is, not a goal
        if scan.exist and scan.role != "avoid" and _locative(toks, i, scan):
            return 1  # "there is a spill on the floor by the sofa": where the spill is
        role, margin = self._mention_role(scan, st)
        m = Mention(
            t.match,
            t.text,
            role,
            margin,
            "first" in scan.clause.markers,
            scan.alt and role == scan.role,
            cue=scan.cue_text if not scan.inherited else scan.cue_text or st.prev_cue,
        )
        st.last_thing = m
        m.seq = st.seq = st.seq + 1.0
        if role == "goal" and scan.way_goal:
            m.final, scan.way_goal = True, False
        if scan.inherited and scan.goal_here is None:
            scan.goal_here = st.carry_goal  # "..., via X and Y": Y is on the same leg
        if role in ("via", "soft_via") and scan.goal_here is not None:
            # "go to the box via the armchair": the armchair comes before the box
            m.seq = scan.goal_here.seq - 0.5 + 0.001 * m.seq
        elif role == "goal":
            scan.goal_here = m
        scan.alt = False
        nxt = toks[i + 1] if i + 1 < len(toks) else None
        if (
            nxt is not None
            and nxt.kind == "word"
            and _is_noun(nxt.text)
            and not _cue_at(toks, i + 1)[0]
        ):
            # "the kitchen door": a map word inside a name the map does not have
            st.unknown.append((t.text + " " + nxt.text, role))
        elif role != "negdest":
            scan.mine.append(m)
        return 1

    def _mention_role(self, scan: _Scan, st: _State) -> tuple[Role, float | None]:
        """Role and margin of the next mention; without a cue it continues the previous
        clause ("go to the fridge, the sofa") or is a destination."""
        margin = scan.dist if scan.dist is not None else scan.back_dist
        if scan.role is not None:
            return scan.role, margin
        if scan.negated:
            return "negdest", margin  # ", not the sofa"
        if not scan.has_cue and st.prev_role:
            if scan.new_sentence:
                scan.exist = True
                return "topic", margin
            scan.inherited = True
            return st.prev_role, (st.prev_margin if margin is None else margin)
        return "goal", margin

    def _word(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> int:
        """A word: a cue phrase starting here, or a word that may name a person or thing."""
        w = toks[i].text
        drawn = self._drawing(toks, i, scan, st)
        if drawn:
            return drawn
        if w in SELF:
            return 1
        if w in SUBJECT_PRONOUNS and st.persons:
            scan.after_person = True  # "he is sitting at the desk": where the person is
            return 1
        if scan.skip[0] <= i < scan.skip[1]:
            scan.wide = scan.wide or w in WIDE_BERTH  # "... a wide berth": read at "give"
            return 1
        if w in GIVE_VERBS:
            given = self._give(toks, i, scan)
            if given:
                return given
        kinds, size = _cue_at(toks, i)
        if scan.after_person and i < scan.person_end:
            return 1  # a word of the person phrase itself
        if scan.after_person:
            # "meet Taylor at the table", "Jamie, who is sitting on the couch": where the
            # person is, so where to fetch them (a longer cue, "by way of", still wins).
            if size == 1 and w in PICKUP_PREPS:
                self._set_role(scan, "pickup", w)
                scan.after_person = False
                return 1
            if w in PICKUP_FILLERS and "pickup" not in kinds:
                return 1
            scan.after_person = "pickup" in kinds
        if "first" in kinds and tuple(t.text for t in toks[i : i + size]) in WAY_CUES:
            to = next((len(w) for w in WAY_TO if _words_at(toks, i + size, w)), 0)
            if to:
                # "on your way to the daybed": the daybed is where the trip ends, and
                # what the rest of the instruction visits comes before it. A negation
                # before ends here ("do not get closer than 40 cm to the table on the
                # way to the fridge").
                words = " ".join(t.raw or t.text for t in toks[i : i + size + to])
                self._set_role(scan, "goal", words)
                scan.negated = False
                scan.way_goal = True
                scan.after_verb = None
                return size + to
        if kinds:
            self._cue(kinds, toks, i, i + size, scan, st)
            return size
        self._plain_word(toks, i, scan, st)
        return 1

    def _give(self, toks: list[Tok], i: int, scan: _Scan) -> int:
        """ "give the plant a wide berth (of half a metre)", "give it 40 cm", "leave the lamp
        plenty of room", "give a wide berth to the plant": the thing is to be kept away
        from, with a wide margin when "wide", "plenty" ... say so and no distance is given.
        How many tokens it took (the verb, or up to "to"), or 0 for any other "give"."""
        j = _berth_end(toks, i + 1)
        if j and _word_at(toks, j) in ("to", "from"):
            # "give a wide berth (of 50 cm) to the plant"
            for t in toks[i + 1 : j]:
                scan.wide = scan.wide or (t.kind == "word" and t.text in WIDE_BERTH)
                if t.kind == "dist" and scan.dist is None:
                    scan.dist = t.value
            self._set_role(scan, "avoid", " ".join(t.raw or t.text for t in toks[i : j + 1]))
            return j + 1 - i
        k = i + 1
        while _word_at(toks, k) in DETERMINERS:
            k += 1
        if (
            k >= len(toks)
            or toks[k].kind not in ("obj", "word")
            or not (toks[k].kind == "obj" or toks[k].text in THING_PRONOUNS)
        ):
            return 0
        if not (k + 1 < len(toks) and toks[k + 1].kind == "dist"):  # "give the table 40 cm"
            end = _berth_end(toks, k + 1)
            if not end:
                return 0
            scan.skip = (k + 1, end)
        self._set_role(scan, "avoid", toks[i].raw or toks[i].text)
        return 1

    def _drawing(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> int:
        """A reference to the user's drawing at ``i`` (how many tokens it took, or 0). In a
        keep-away role ("avoid the area I circled", "there is a spill I drew") it is no
        mention and no unknown name: the sketch's loops give the constraint. After a map
        object, "(that) I circled" only says how the user showed it: the object stays."""
        if not scan.drawing_words:
            return 0
        if i > 0 and toks[i - 1].kind == "obj":
            end = _drawn_clause(toks, i + (_word_at(toks, i) in DRAW_RELATIVES))
            if end:
                return end - i  # "the breakfast bar (that) I circled": the bar is named
        size = _drawing_ref(toks, i)
        if not size or _peek_role(scan, st) not in ("avoid", "topic"):
            return 0
        phrase = " ".join(t.raw or t.text for t in toks[i : i + size])
        st.drawings.append(f"{scan.cue_text} {phrase}".strip())
        st.last_thing = None  # "..., and do not touch it": the drawing, nothing of the map
        scan.after_verb = None
        return size

    @staticmethod
    def _set_role(scan: _Scan, role: Role, words: str) -> None:
        scan.role = role
        scan.has_cue = True
        scan.inherited = False
        scan.cue_text = words

    def _cue(
        self,
        kinds: list[CueKind],
        toks: list[Tok],
        start: int,
        end: int,
        scan: _Scan,
        st: _State,
    ) -> None:
        """A cue phrase (``start`` to before ``end``): it sets the role of what follows."""
        words = " ".join(t.raw or t.text for t in toks[start:end])
        if "exist" in kinds:
            scan.exist = True
            self._set_role(scan, "topic", words)
            return
        if "pickup" in kinds and scan.role != "avoid" and not _after_distance(toks, start):
            # "take Alex to the fridge from the drawer": where Alex is fetched; without a
            # person "from" is where the trip starts, and "out of" keeps out.
            if st.persons or st.takes_person:
                self._set_role(scan, "pickup", words)
                return
            if kinds == ["pickup"]:
                self._set_role(scan, "origin", words)
                return
        leg = (scan.goal_here, scan.role) if scan.mine else (st.carry_goal, st.prev_role)
        if "then" in kinds and "goal" not in kinds and leg[0] is not None:
            last_role = leg[1]
            if last_role in ("via", "soft_via"):
                # "to the cupboard via the shelf and then the desk": the next stop on that leg
                self._set_role(scan, last_role, words)
                scan.inherited = not scan.mine
                return
        if set(kinds) & ROLE_CUES:
            scan.has_cue = True
        if "neg" in kinds and not _cancels_negation(toks, end):
            scan.negated = True
            if scan.role in ("goal", "via", "soft_via"):
                scan.role = "negdest"  # "go to the fridge, not the sofa"
        scan.wide = scan.wide or "wide" in kinds
        scan.alt = scan.alt or "or" in kinds
        if "first" in kinds:
            for m in scan.mine:
                m.first = True
            if scan.inherited:
                # "stop by the vase and the piano on the way": the whole list comes first
                role = scan.mine[-1].role if scan.mine else None
                for m in reversed(st.mentions):
                    if m.role != role:
                        break
                    m.first = True
            scan.clause.markers.add("first")
        scan.after_verb = None
        for verb in PERSON_VERBS:
            if verb in kinds:
                st.task_cues.add(verb)
                st.task_words.append(words)
                scan.after_verb = verb
        if "take" in kinds:
            scan.after_verb = "take"
            st.task_words.append(words)
        new_role = _role_of(kinds)
        if new_role is not None:
            # Under a negation every movement is something to avoid ("never go near").
            scan.role = "avoid" if scan.negated and new_role != "avoid" else new_role
            scan.inherited = False
            scan.cue_text = words if not scan.negated else f"not {words}"

    def _plain_word(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> None:
        """A word that is no cue: a reference to a person or a thing the map may not have."""
        w = toks[i].text
        person_verb = scan.after_verb is not None and scan.after_verb != "take"
        ref = st.last_thing
        if (
            w in THING_PRONOUNS
            and ref is not None
            and scan.role is not None
            and (w == "it" or i + 1 == len(toks) or toks[i + 1].kind != "word")
        ):
            self._refer(ref, scan, st, w)
            return
        if w in DETERMINERS or w in PRONOUNS:
            phrase = self._unknown_phrase(toks, i)
            if phrase and (scan.role is not None or scan.after_verb):
                scan.person_end = i + 1 + len(phrase.split())
                if person_verb or _is_person_phrase(phrase):
                    st.persons.append((phrase, None))
                    scan.after_person = True
                elif scan.after_verb == "take":
                    st.persons.append((phrase, None))
                    st.takes_person = True
                    scan.after_person = True
                else:
                    st.unknown.append((phrase, scan.role or "goal"))
                scan.after_verb = None
            elif w in PRONOUNS and (person_verb or scan.after_verb == "take"):
                st.persons.append((w, None))
                st.takes_person = st.takes_person or scan.after_verb == "take"
                scan.after_verb = None
                scan.after_person = True
        elif (person_verb or scan.after_verb == "take") and _is_noun(w) and w not in NOT_A_PERSON:
            st.persons.append((w, None))  # "follow Sam": a name the map does not know
            st.takes_person = st.takes_person or scan.after_verb == "take"
            scan.after_verb = None
            scan.after_person = True

    def _refer(self, ref: Mention, scan: _Scan, st: _State, word: str) -> None:
        """ "it" after a cue: the last thing mentioned, in this clause's role ("there is a
        spill, avoid it"); a thing only said to be there takes the role itself."""
        role, margin = self._mention_role(scan, st)
        cue = f"{scan.cue_text} {word} (=".strip()
        if ref.role == "topic" and role not in _NOT_INHERITED:
            ref.role, ref.margin, ref.cue = role, margin, cue
            scan.referred.append(ref)
            st.seq += 1.0
            ref.seq = st.seq
            return
        m = Mention(ref.match, ref.text, role, margin, False, False, cue=cue)
        m.seq = st.seq = st.seq + 1.0
        if role == "goal" and scan.way_goal:
            m.final, scan.way_goal = True, False
        if role == "goal":
            scan.goal_here = m
        scan.mine.append(m)

    def _end_clause(self, scan: _Scan, st: _State) -> None:
        """Hand the clause's mentions, and what the next clause may inherit, to ``st``."""
        if scan.wide:
            for m in scan.mine + scan.referred:
                if m.role == "avoid" and m.margin is None:
                    m.margin = WIDE_MARGIN
        st.mentions += scan.mine
        route = [m for m in scan.mine if m.role not in _NOT_INHERITED]
        last = route[-1] if route else None
        st.carry_goal = scan.goal_here if last and last.role in ("via", "soft_via") else None
        if scan.role is not None and scan.role not in _NOT_INHERITED:
            st.prev_role = scan.role
            st.prev_margin = scan.first_dist
            st.prev_cue = scan.cue_text
        elif not scan.inherited and last:
            st.prev_role = last.role
            st.prev_margin = last.margin
            st.prev_cue = last.cue

    def _unknown_phrase(self, toks: list[Tok], i: int) -> str:
        """The noun phrase after a determiner at ``i`` when no map name is in it."""
        words: list[str] = []
        j = i + 1
        while j < len(toks) and len(words) < 3:
            t = toks[j]
            if t.kind != "word" or _cue_at(toks, j)[0] or t.text in DETERMINERS:
                break
            if t.text in PICKUP_PREPS or t.text in MODIFIERS:
                break  # a preposition ends the noun phrase: "the person at the sofa"
            words.append(t.text)
            j += 1
        if j < len(toks) and toks[j].kind in ("obj", "person", "vip"):
            return ""  # "the big sofa": the name follows
        nouns = [w for w in words if _is_noun(w) or w in PERSON_NOUNS]
        if not nouns and len(words) > 1 and words[-1] == "room" and not _is_modifier(toks, i + 1):
            return " ".join(words)  # "the living room" on a map without rooms
        return " ".join(words) if nouns else ""

    # -- the plan ----------------------------------------------------------------------
    def _distance_question(self, said: list[float], avoided: list[Mention]) -> str | None:
        """The question about a distance the plan cannot use, or None: one that is no
        number, negative or longer than the map (a margin is never silently dropped or
        guessed), or one that no object takes as its margin ("keep 30 cm away")."""
        x0, y0, x1, y1 = self.smap.static_map.bounds
        extent = math.hypot(x1 - x0, y1 - y0)
        for d in said:
            if not (math.isfinite(d) and 0.0 <= d <= extent):
                owner = next((m for m in avoided if m.margin is d or m.margin == d), None)
                name = owner.match.objects[0] if owner is not None else None
                return clarify.bad_distance(self.smap, d, extent, MAX_MARGIN, name)
        used = {m.margin for m in avoided}
        for d in said:
            if d not in used:
                return clarify.distance_from_what(self.smap, d)
        return None

    def _assemble(self, st: _State) -> PlanSpec:
        smap = self.smap
        mentions, persons, unknown = st.mentions, st.persons, st.unknown
        task_cues, takes_person = st.task_cues, st.takes_person
        for m in mentions:
            if m.role == "topic":
                m.role = "avoid"  # a thing said to be in the way, and nothing more said of it
        pickups = [m for m in mentions if m.role == "pickup"]
        pickup = pickups[0].match.objects[0] if pickups else None
        ids = sorted({p for _, p in persons if p is not None})
        unknown_people = [t for t, p in persons if p is None]
        dests = sorted(
            (m for m in mentions if m.role in ("goal", "via", "soft_via")), key=lambda m: m.seq
        )
        goal_ms = [m for m in dests if m.role == "goal"]
        task: Task
        if "follow" in task_cues and "guide" not in task_cues:
            task = "follow"
        elif "guide" in task_cues or takes_person:
            task = "guide"
        elif "along" in task_cues:
            task = "guide" if goal_ms else "follow"
        elif ids or unknown_people:
            task = "guide" if goal_ms else "follow"
            if not goal_ms:
                who = clarify.person(smap, ids[0]) if ids else unknown_people[0]
                return PlanSpec(
                    task="follow",
                    vip=ids[0] if ids else None,
                    pickup=pickup,
                    clarify=clarify.what_to_do_with(smap, who),
                )
        else:
            task = "goto"

        def ask(question: str) -> PlanSpec:
            vip = ids[0] if len(ids) == 1 else None
            return PlanSpec(task=task, vip=vip, pickup=pickup, clarify=question)

        # Nothing is guessed: unknown names, ambiguous references and alternatives ask.
        for phrase, role in unknown:
            if role == "origin":
                continue  # where the trip starts is where the robot is
            if role == "pickup":
                return ask(clarify.unknown_pickup(smap, phrase))
            return ask(clarify.unknown_reference(smap, phrase, role))
        if task in ("follow", "guide"):
            if len(ids) > 1:
                return ask(clarify.which_person(smap, ids))
            if not ids:
                verb = "follow" if task == "follow" else "guide"
                generic = all(p in PRONOUNS or _is_person_phrase(p) for p in unknown_people)
                if pickup is not None and generic:
                    # The map's people have no positions, so the place names nobody.
                    return ask(clarify.who_at(smap, pickup, verb))
                if unknown_people and unknown_people[0] not in PRONOUNS:
                    return ask(clarify.unknown_person(smap, unknown_people[0], verb))
                return ask(clarify.who_question(smap, verb))
        for m in mentions:
            if len(m.match.objects) > 1:
                return ask(clarify.which_object(smap, m.text, m.match.objects))
        for k, m in enumerate(dests):
            if m.alternative and k > 0:
                a, b = dests[k - 1].match.objects[0], m.match.objects[0]
                return ask(clarify.which_destination(smap, a, b))

        goal: str | None = None
        via_ms = list(dests)
        goal_cands = [m for m in goal_ms if not m.first]
        finals = [m for m in goal_ms if m.final]
        if finals:
            # "on your way to the daybed, stop by the ottoman": every other stop is before it
            gm = finals[-1]
            goal = gm.match.objects[0]
            via_ms = [m for m in dests if m is not gm and m.match.objects[0] != goal]
            st.goal_mention = gm
        elif goal_cands:
            gm = goal_cands[-1]
            goal = gm.match.objects[0]
            via_ms.remove(gm)
            st.goal_mention = gm
        elif dests and dests[-1].role == "soft_via" and not dests[-1].first:
            goal = dests[-1].match.objects[0]
            st.goal_mention = via_ms.pop()
        elif goal_ms:
            gm = goal_ms[-1]
            goal = gm.match.objects[0]
            via_ms.remove(gm)
            st.goal_mention = gm
        last = dests[-1] if dests else None
        gm_ = st.goal_mention
        if (
            not finals
            and goal is not None
            and gm_ is not None
            and last is not None
            and last is not gm_
            and last.seq > gm_.seq
            and last.role == "soft_via"
            and not last.first
            and last.cue in FINAL_STOPS
            and smap.is_region(goal)
            and not smap.is_region(last.match.objects[0])
        ):
            # "head into the bedroom and stop at the wardrobe": the room is on the way,
            # the trip stops at the wardrobe
            via_ms.remove(last)
            via_ms.append(gm_)
            via_ms.sort(key=lambda m: m.seq)
            goal = last.match.objects[0]
            st.goal_mention = last
        via_ms.sort(key=lambda m: not m.first)  # stable: "first" ones lead, order kept
        via = [m.match.objects[0] for m in via_ms]
        constraints = [
            ConstraintSpec(m.match.objects[0], m.margin) for m in mentions if m.role == "avoid"
        ]
        if task == "follow":
            goal, via = None, []
        question = self._distance_question(st.said, [m for m in mentions if m.role == "avoid"])
        if question is not None:
            return ask(question)
        return PlanSpec(
            task=task,
            vip=ids[0] if ids else None,
            goal=goal,
            via=via,
            constraints=constraints,
            pickup=pickup,
        )


def _peek_role(scan: _Scan, st: _State) -> Role | None:
    """The role the next mention would take (:meth:`RulesBackend._mention_role`, without
    its side effects)."""
    if scan.role is not None:
        return scan.role
    if scan.negated:
        return "negdest"
    if not scan.has_cue and st.prev_role:
        return "topic" if scan.new_sentence else st.prev_role
    return "goal"


def _vip_id(value: float) -> int:
    """A VIP id as said; one too long to be any id is kept as a number that is not valid
    either, so the plan asks for a valid one."""
    return int(value) if value < _NO_VIP else _NO_VIP


_NO_VIP = 10**9
"""Stands for a VIP number too long to hold ("vip 99999999999999999999")."""


def _is_modifier(toks: list[Tok], i: int) -> bool:
    """Whether the object at ``i`` only says where the previous one is."""
    j = i - 1
    while j >= 0 and toks[j].kind == "word" and toks[j].text in DETERMINERS:
        j -= 1
    if j < 1 or toks[j].kind != "word":
        return False
    if toks[j].text in MODIFIERS:
        return toks[j - 1].kind == "obj"
    if j >= 2 and (toks[j - 1].text, toks[j].text) in MODIFIER_PAIRS:
        return toks[j - 2].kind == "obj"
    return False


def _cue_at(toks: list[Tok], i: int) -> tuple[list[CueKind], int]:
    """The cue kinds of the longest cue phrase starting at token ``i`` and its length."""
    for size in range(min(CUE_MAX, len(toks) - i), 0, -1):
        span = toks[i : i + size]
        if any(t.kind != "word" for t in span):
            continue
        kinds = CUE_TABLE.get(tuple(t.text for t in span))
        if kinds:
            return kinds, size
    return [], 1


def _locative(toks: list[Tok], i: int, scan: _Scan) -> bool:
    """Whether the object at ``i``, in a "there is ..." clause, only says where the thing
    is: after the thing itself, or after a preposition of place ("water near the vase")."""
    if any(m.role == "topic" for m in scan.mine) or scan.role != "topic":
        return True
    j = i - 1
    while j >= 0 and toks[j].kind == "word" and toks[j].text in DETERMINERS:
        j -= 1
    return j >= 0 and toks[j].kind == "word" and toks[j].text in MODIFIERS | PICKUP_PREPS


def _names_own(toks: list[Tok], k: int) -> bool:
    """Whether the distance at ``k`` names its own object ("within 40 cm of the table",
    "1 m away from the sofa"), so it is no margin of an object said before it ("without
    touching the mat or coming within 40 cm of the table": the mat keeps its own)."""
    j = k + 1
    if _word_at(toks, j) not in DIST_LINKS and _word_at(toks, j) != "away":
        return False
    while _word_at(toks, j) in DIST_LINKS or _word_at(toks, j) in ("away", "clear"):
        j += 1
    while _word_at(toks, j) in DETERMINERS:
        j += 1
    return j < len(toks) and toks[j].kind == "obj"


def _berth_end(toks: list[Tok], k: int) -> int:
    """Where "a wide berth (of 50 cm)", "plenty of room", "some space" starting at ``k``
    ends, or 0 when no such phrase starts there."""
    j = k
    while j < len(toks) and j - k < 5 and _word_at(toks, j) in BERTH_FILLERS:
        j += 1
    if _word_at(toks, j) not in BERTH_NOUNS:
        return 0
    j += 1
    if _word_at(toks, j) == "of" and j + 1 < len(toks) and toks[j + 1].kind == "dist":
        j += 2  # "a wide berth of half a metre"
    return j


def _words_at(toks: list[Tok], i: int, words: tuple[str, ...]) -> bool:
    """Whether the words at ``i`` are ``words``."""
    return all(_word_at(toks, i + n) == w for n, w in enumerate(words))


def _after_distance(toks: list[Tok], i: int) -> bool:
    """ "stay 50 cm from": the word at ``i`` links a distance to its object."""
    return i > 0 and toks[i - 1].kind == "dist"


def _role_of(kinds: list[CueKind]) -> Role | None:
    for k, role in _CUE_ROLES.items():
        if k in kinds:
            return role
    return None


def _cancels_negation(toks: list[Tok], j: int) -> bool:
    """ "do not forget to pass the box", "never mind": not a prohibition."""
    nxt = toks[j].text if j < len(toks) and toks[j].kind == "word" else ""
    return nxt in NOT_A_BAN


def _only_markers(toks: list[Tok]) -> bool:
    i = 0
    while i < len(toks):
        kinds, size = _cue_at(toks, i)
        if (not kinds or not set(kinds) <= {"first", "then"}) and toks[
            i
        ].text not in MARKER_FILLERS:
            return False
        i += size
    return True


def _is_noun(w: str) -> bool:
    """Whether ``w`` could name a thing (not a function word, adverb or gerund)."""
    return (
        w not in STOP
        and w not in DETERMINERS
        and w not in SELF
        and not w.endswith(("ly", "ing"))
        and len(w) > 1
    )


def _is_person_phrase(phrase: str) -> bool:
    return any(w in PERSON_NOUNS for w in phrase.split())


# -- references to the user's drawing ------------------------------------------------------


def refers_to_drawing(text: str, map_: StaticMap | SemanticMap | str | Path) -> bool:
    """Whether ``text`` keeps away from something the user drew on ``map_`` ("avoid the
    area I circled", "keep off my sketch"): a constraint only the sketch can place, so a
    plan without a drawn loop has to ask for one (:func:`lim2n.plan.fuse`)."""
    if not DRAWING_WORD_RE.search(text.lower()):
        return False
    return RulesBackend(SemanticMap.load(map_)).refers_to_drawing(text)


def _drawing_ref(toks: list[Tok], i: int) -> int:
    """How many tokens from ``i`` name something the user drew, or 0.

    A noun phrase whose head is the drawing: any noun with a drawing verb in a relative
    clause or as a participle ("the wet patch (that) I circled (on the map)", "the area
    marked", "the circled area", "what I drew"), or a name of the drawing itself ("the
    sketch", "my drawing", "the red circle"). A map object ends the phrase, so "the
    breakfast bar I circled" is no drawing reference: the object is named, not drawn.
    """
    text = _word_at(toks, i)
    det = text in DETERMINERS
    j = i + 1 if det else i
    if not det and text in DRAW_WHAT:
        return max(_drawn_clause(toks, i + 1) - i, 0)
    head = _word_at(toks, j)
    if head in DRAW_VERBS and head != "drew":
        # "the circled area", "the marked off spot"
        k = j + 1 + (_word_at(toks, j + 1) in DRAW_PARTICLES)
        end = _noun_run(toks, k)
        return _drawing_tail(toks, end) - i if end > k else 0
    if not det and not (_is_noun(head) or head in DRAW_PLACE_NOUNS):
        return 0
    end = _noun_run(toks, j)
    if end == j:
        return 0
    k = end + (_word_at(toks, end) in DRAW_RELATIVES)
    clause_end = _drawn_clause(toks, k)
    if clause_end:
        return clause_end - i  # "the area (that) I circled", "the spot marked on the map"
    if det and _word_at(toks, end - 1) in DRAW_NOUNS:
        return _drawing_tail(toks, end) - i  # "the sketch", "my drawing", "the red circle"
    return 0


def _drawn_clause(toks: list[Tok], k: int) -> int:
    """Where "I (have just) circled (a loop round) (on the map)" starting at ``k`` ends, or
    0. Without a subject the verb must be a participle ("the area marked on the map")."""
    subject = _word_at(toks, k) in DRAW_SUBJECTS
    m = k + subject
    while _word_at(toks, m) in DRAW_AUX:
        m += 1
    verb = _word_at(toks, m)
    if verb not in DRAW_VERBS or (not subject and verb == "drew"):
        return 0
    m += 1
    # "the spot I drew a circle round": what was drawn, then where
    n = m + (_word_at(toks, m) in DETERMINERS)
    if _word_at(toks, n) in DRAW_NOUNS | DRAW_MARKS:
        m = n + 1
    m = _drawing_tail(toks, m)
    if _word_at(toks, m) in DRAW_PARTICLES:
        m = _drawing_tail(toks, m + 1)
    return m


def _drawing_tail(toks: list[Tok], k: int) -> int:
    """Past what still belongs to the drawing after ``k``: "on the map", "in red", "earlier"."""
    while True:
        w = _word_at(toks, k)
        if w in DRAW_TAIL_ADVERBS:
            k += 1
            continue
        if w in DRAW_TAIL_PREPS:
            n = k + 1 + (_word_at(toks, k + 1) in DETERMINERS)
            if _word_at(toks, n) in DRAW_TAIL_OBJECTS:
                k = n + 1
                continue
        return k


def _noun_run(toks: list[Tok], k: int) -> int:
    """The end of the words of a noun phrase from ``k`` (at most four): plain words, up to
    a map object, a determiner, a preposition, who drew, or a cue ("the wet patch I ...";
    the drawing nouns and "big", "safe" that are cues too do not end it)."""
    end = k
    while end < len(toks) and end - k < 4 and toks[end].kind == "word":
        w = toks[end].text
        if w in DETERMINERS or w in MODIFIERS or w in PICKUP_PREPS or w in DRAW_SUBJECTS:
            break
        if w in DRAW_RELATIVES or w in DRAW_VERBS or w in DRAW_AUX or w in SELF:
            break
        kinds = _cue_at(toks, end)[0]
        if kinds and w not in DRAW_NOUNS and set(kinds) != {"wide"}:
            break
        end += 1
    return end


def _word_at(toks: list[Tok], i: int) -> str:
    """The word at ``i``, or "" for anything else (or past the end)."""
    return toks[i].text if 0 <= i < len(toks) and toks[i].kind == "word" else ""
