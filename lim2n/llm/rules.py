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

The words it knows are in :mod:`lim2n.llm.words` and its questions in
:mod:`lim2n.llm.clarify`; here is only how they are read.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from lim2n.llm import clarify
from lim2n.llm.interpreter import MAX_MARGIN, ConstraintSpec, PlanSpec, Task
from lim2n.llm.semantic_map import Match, SemanticMap, singular
from lim2n.llm.words import (
    BARE_DIST_RE,
    CLAUSE_BREAKS,
    CONTRACTIONS_RE,
    CUE_MAX,
    CUE_TABLE,
    DETERMINERS,
    DIST_LINKS,
    DIST_RE,
    FRACTIONS,
    MALFORMED_RE,
    MARKER_FILLERS,
    MINUS_RE,
    MODIFIER_PAIRS,
    MODIFIERS,
    NOT_A_BAN,
    NUMWORD_RE,
    ONES,
    PERSON_NOUNS,
    PERSON_VERBS,
    PRONOUNS,
    ROLE_CUES,
    SELF,
    SEPARATOR_RE,
    STOP,
    TENS,
    TOKEN_RE,
    UNITS,
    VIP_RE,
    CueKind,
    PersonVerb,
    Role,
    TokKind,
    Verb,
)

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


@dataclass
class _Scan:
    """Where the reading of one clause stands, token by token."""

    clause: Clause
    first_dist: float | None
    """The clause's first distance: the margin of mentions that have none of their own."""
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
    def _plan(self, sentences: list[list[Clause]]) -> PlanSpec:
        st = _State()
        for sentence in sentences:
            for clause in sentence:
                self._clause(clause, st)
        return self._assemble(st)

    def _clause(self, clause: Clause, st: _State) -> None:
        """Give each mention of one clause its role, margin and order marks."""
        toks = clause.toks
        scan = _Scan(clause, first_dist=next((t.value for t in toks if t.kind == "dist"), None))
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
        st.takes_person = st.takes_person or scan.after_verb == "take"
        scan.after_verb = None
        return 1

    def _distance(self, toks: list[Tok], i: int, scan: _Scan) -> int:
        """A distance: the margin of the next mentions, and a cue to avoid when it is
        "40 cm from", "1 m away from", "half a metre clear of"."""
        scan.dist = toks[i].value
        nxt = [x.text for x in toks[i + 1 : i + 3] if x.kind == "word"]
        if nxt and (nxt[0] in DIST_LINKS or nxt[:2] == ["away", "from"]):
            scan.role = "avoid"
            scan.has_cue = True
        return 1

    def _object(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> int:
        """A map object: a mention with the role the cues before it give."""
        t = toks[i]
        assert t.match is not None
        scan.after_verb = None
        if _is_modifier(toks, i):
            return 1  # "the fridge in the kitchen": where the fridge is, not a goal
        role, margin = self._mention_role(scan, st)
        m = Mention(
            t.match,
            t.text,
            role,
            margin,
            "first" in scan.clause.markers,
            scan.alt and role == scan.role,
        )
        m.seq = st.seq = st.seq + 1.0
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
        margin = scan.dist if scan.dist is not None else scan.first_dist
        if scan.role is not None:
            return scan.role, margin
        if scan.negated:
            return "negdest", margin  # ", not the sofa"
        if not scan.has_cue and st.prev_role:
            scan.inherited = True
            return st.prev_role, (st.prev_margin if margin is None else margin)
        return "goal", margin

    def _word(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> int:
        """A word: a cue phrase starting here, or a word that may name a person or thing."""
        if toks[i].text in SELF:
            return 1
        kinds, size = _cue_at(toks, i)
        if kinds:
            self._cue(kinds, toks, i + size, scan, st)
            return size
        self._plain_word(toks, i, scan, st)
        return 1

    def _cue(
        self, kinds: list[CueKind], toks: list[Tok], end: int, scan: _Scan, st: _State
    ) -> None:
        """A cue phrase (ending before ``end``): it sets the role of what follows."""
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
            scan.clause.markers.add("first")
        scan.after_verb = None
        for verb in PERSON_VERBS:
            if verb in kinds:
                st.task_cues.add(verb)
                scan.after_verb = verb
        if "take" in kinds:
            scan.after_verb = "take"
        new_role = _role_of(kinds)
        if new_role is not None:
            # Under a negation every movement is something to avoid ("never go near").
            scan.role = "avoid" if scan.negated and new_role != "avoid" else new_role

    def _plain_word(self, toks: list[Tok], i: int, scan: _Scan, st: _State) -> None:
        """A word that is no cue: a reference to a person or a thing the map may not have."""
        w = toks[i].text
        person_verb = scan.after_verb is not None and scan.after_verb != "take"
        if w in DETERMINERS or w in PRONOUNS:
            phrase = self._unknown_phrase(toks, i)
            if phrase and (scan.role is not None or scan.after_verb):
                if person_verb or _is_person_phrase(phrase):
                    st.persons.append((phrase, None))
                elif scan.after_verb == "take":
                    st.persons.append((phrase, None))
                    st.takes_person = True
                else:
                    st.unknown.append((phrase, scan.role or "goal"))
                scan.after_verb = None
            elif w in PRONOUNS and person_verb:
                st.persons.append((w, None))
                scan.after_verb = None
        elif person_verb and _is_noun(w):
            st.persons.append((w, None))  # "follow Sam": a name the map does not know
            scan.after_verb = None

    def _end_clause(self, scan: _Scan, st: _State) -> None:
        """Hand the clause's mentions, and what the next clause may inherit, to ``st``."""
        if scan.wide:
            for m in scan.mine:
                if m.role == "avoid" and m.margin is None:
                    m.margin = WIDE_MARGIN
        st.mentions += scan.mine
        last = scan.mine[-1] if scan.mine else None
        st.carry_goal = scan.goal_here if last and last.role in ("via", "soft_via") else None
        if scan.role is not None and scan.role != "negdest":
            st.prev_role = scan.role
            st.prev_margin = scan.first_dist
        elif not scan.inherited and last:
            st.prev_role = last.role
            st.prev_margin = last.margin

    def _unknown_phrase(self, toks: list[Tok], i: int) -> str:
        """The noun phrase after a determiner at ``i`` when no map name is in it."""
        words: list[str] = []
        j = i + 1
        while j < len(toks) and len(words) < 3:
            t = toks[j]
            if t.kind != "word" or _cue_at(toks, j)[0] or t.text in DETERMINERS:
                break
            words.append(t.text)
            j += 1
        if j < len(toks) and toks[j].kind in ("obj", "person", "vip"):
            return ""  # "the big sofa": the name follows
        nouns = [w for w in words if _is_noun(w) or w in PERSON_NOUNS]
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
                    clarify=clarify.what_to_do_with(smap, who),
                )
        else:
            task = "goto"

        def ask(question: str) -> PlanSpec:
            return PlanSpec(task=task, vip=ids[0] if len(ids) == 1 else None, clarify=question)

        # Nothing is guessed: unknown names, ambiguous references and alternatives ask.
        for phrase, role in unknown:
            return ask(clarify.unknown_reference(smap, phrase, role))
        if task in ("follow", "guide"):
            if len(ids) > 1:
                return ask(clarify.which_person(smap, ids))
            if not ids:
                verb = "follow" if task == "follow" else "guide"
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
        if goal_cands:
            gm = goal_cands[-1]
            goal = gm.match.objects[0]
            via_ms.remove(gm)
        elif dests and dests[-1].role == "soft_via" and not dests[-1].first:
            goal = dests[-1].match.objects[0]
            via_ms.pop()
        elif goal_ms:
            gm = goal_ms[-1]
            goal = gm.match.objects[0]
            via_ms.remove(gm)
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
        )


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
