"""Generate the language corpus: instructions with gold roles, split by template and by map.

    .venv/bin/python benchmarks/language_corpus.py [--seed 18] [--out tests/data/language]

Sentences are built the way RoboCup@Home's GPSR command generator builds commands: a
template of the sentence's structure whose ``$nonterminals`` expand to one of several
phrasings (verbs, prepositions, politeness, distance words) and whose ``{slots}`` are filled
with things drawn from the map (objects, rooms, people, hazards). The template says which
role each slot plays, so every instruction carries its gold labels: the task, the VIP, the
goal, the ordered via points, the pick-up place of the VIP (never a via point or the goal),
the constraint set with margins, and whether (and why) the robot should ask back.

Splits (every held-out file has ``heldout`` in its name; never tune a parser on them):

* ``dev.jsonl``: the dev templates on the apartment and the home map;
* ``heldout_templates.jsonl``: templates never used in dev, on the same two maps;
* ``heldout_map.jsonl``: the dev templates on the held-out station map (new names, rooms
  and people, the same sentence structures: it isolates what a new map does).

``heldout_handwritten.jsonl`` is written by hand, not by this script.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from lim2n.envs.static_map import MapObject, Region, StaticMap

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "data" / "language"
MAPS = {
    "apartment": "apartment",
    "home": "tests/data/language/maps/home.yaml",
    "station": "tests/data/language/maps/heldout_station.yaml",
}
"""Map key → how a corpus line names the map (a built-in name or a path from the repo root)."""
DEV_MAPS = ("apartment", "home")
HELDOUT_MAP = "station"
SEED = 18
DEFAULT_SAFETY_MARGIN = 0.3
"""Gold margin in m where a safety zone's distance is not said (the interpreter's default
when this corpus was made; fixed here so the corpus does not move with the code)."""
MAX_MARGIN = 2.0
"""Largest margin in m a plan may ask for; a farther distance must be asked back."""
PER_TEMPLATE = {"dev": 11, "heldout_templates": 11, "heldout_map": 9}
"""Instructions drawn per (template, map) in each split (fewer where duplicates fall out)."""
SPLITS = ("dev", "heldout_templates", "heldout_map")
GOLD_KEYS = frozenset({"task", "vip", "goal", "via", "pickup", "constraints", "clarify"})
"""What every line's ``gold`` must hold."""
GENERIC = {"room", "area", "zone", "region", "place", "spot", "space", "part", "corner", "side"}

# -- the grammar: nonterminals and their phrasings -------------------------------------------
GRAMMAR: dict[str, list[str]] = {
    "please": ["", "", "please ", "robot, ", "could you ", "can you please ", "I want you to "],
    "go": [
        "go to",
        "head to",
        "navigate to",
        "move to",
        "drive to",
        "make your way to",
        "get to",
        "proceed to",
        "relocate to",
        "walk to",
        "head over to",
        "travel to",
        "go over to",
        "roll over to",
    ],
    "via": ["via", "by way of", "passing by", "going past", "past"],
    "guideverb": [
        "guide",
        "take",
        "lead",
        "escort",
        "accompany",
        "bring",
        "conduct",
        "walk",
    ],
    "guide": [
        "guide {P} to the {G}",
        "take {P} to the {G}",
        "lead {P} to the {G}",
        "escort {P} to the {G}",
        "accompany {P} to the {G}",
        "bring {P} to the {G}",
        "show {P} how to get to the {G}",
        "show {P} the way to the {G}",
        "help {P} get to the {G}",
    ],
    "them": ["escort them", "take them", "lead them", "guide them", "bring them"],
    "follow": [
        "follow {P}",
        "walk behind {P}",
        "go after {P}",
        "stay behind {P}",
        "keep following {P}",
        "come along behind {P}",
        "tail {P}",
    ],
    "avoid": [
        "avoid the {A}",
        "don't step on the {A}",
        "stay off the {A}",
        "do not walk on the {A}",
        "keep off the {A}",
        "don't drive over the {A}",
        "go around the {A}",
        "steer clear of the {A}",
    ],
    "hazard": [
        "There is a {H} on the floor, avoid it.",
        "Careful, there's a {H} there; don't step on it.",
        "Watch out for the {H} and stay off it.",
        "Someone left a {H} on the floor, keep off it.",
        "There's a {H} on the way. Avoid it.",
    ],
    "keep": [
        "keep {D} away from the {K}",
        "stay {D} from the {K}",
        "keep at least {D} from the {K}",
        "maintain a distance of {D} from the {K}",
        "keep a {DN} distance from the {K}",
        "stay at least {D} away from the {K}",
        "don't get closer than {D} to the {K}",
        "keep {D} of space between you and the {K}",
    ],
    "near": ["don't go near the {KN}", "keep away from the {KN}", "stay clear of the {KN}"],
}

DISTANCE_WORDS = {
    0.5: ["half a meter", "half a metre"],
    1.0: ["one meter", "a metre", "1 meter", "at least one metre"],
    2.0: ["two meters", "two metres"],
    1.5: ["one and a half meters"],
}
MARGINS = (0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0)
BAD_DISTANCES = (
    ("three meters", 3.0),
    ("5 m", 5.0),
    ("10 meters", 10.0),
    ("300 cm", 3.0),
    ("four metres", 4.0),
    ("2.5 m", 2.5),
)
UNKNOWN_PLACES = (
    "garage",
    "swimming pool",
    "balcony",
    "garden shed",
    "printer",
    "bathtub",
    "parking lot",
    "wardrobe",
    "aquarium",
    "fireplace",
    "photocopier",
    "bus stop",
)
MISSPELLINGS = {
    "refrigerator": "refridgerator",
    "fridge": "frige",
    "sofa": "sofaa",
    "couch": "cauch",
    "bookshelf": "bookshelff",
    "cupboard": "cubboard",
    "cabinet": "cabinett",
    "television": "televison",
    "piano": "pianno",
    "stove": "stoove",
    "escalator": "escelator",
    "elevator": "elevater",
    "checkout": "chekout",
    "fountain": "fountian",
    "turnstile": "turnstyle",
    "vending": "vendng",
    "drawer": "drawr",
    "armchair": "armchiar",
    "counter": "countre",
}


def distance_phrase(rng: random.Random, metres: float) -> str:
    """One way to say ``metres``: digits with a unit, centimetres, or words."""
    forms = [f"{metres:g} m", f"{metres:g} meters", f"{metres:g} metres"]
    if metres < 1.0:
        forms += [f"{round(metres * 100)} cm", f"{round(metres * 100)} centimetres"]
    forms += DISTANCE_WORDS.get(metres, [])
    return rng.choice(forms)


def compact_distance(rng: random.Random, metres: float) -> str:
    """A distance used as an adjective: ``a 0.6 m distance``, ``a 50 cm distance``."""
    forms = [f"{metres:g} m"] + ([f"{round(metres * 100)} cm"] if metres < 1.0 else [])
    return rng.choice(forms)


# -- the map's vocabulary ----------------------------------------------------------------------
def _tokens(phrase: str) -> list[str]:
    return re.findall(r"[a-z0-9]+", phrase.lower().replace("_", " "))


def _head(phrase: str) -> str:
    """The head noun: the last word that is not a number ("chair 1" → "chair")."""
    toks = [t for t in _tokens(phrase) if not t.isdigit() and t not in ("one", "two", "three")]
    return toks[-1] if toks else ""


@dataclass
class Vocab:
    """What a map lets a sentence name, and how."""

    key: str
    ref: str
    phrases: dict[str, list[str]]
    """Place name → unambiguous ways to say it (without article)."""
    visible: list[str]
    invisible: list[str]
    regions: list[str]
    people: list[tuple[str, int]]
    ambiguous: dict[str, list[str]]
    """Head noun → the places it could mean (two or more)."""
    unknown: list[str] = field(default_factory=list)
    shapes: dict[str, Polygon] = field(default_factory=dict)
    """Place name → footprint or area (to keep a drawn plan feasible)."""


def vocab(key: str) -> Vocab:
    """The vocabulary of one corpus map, from its file."""
    ref = MAPS[key]
    smap = StaticMap.load(ref if ref == "apartment" else ROOT / ref)
    said: dict[str, list[str]] = {}
    things: list[MapObject | Region] = [*smap.objects, *smap.regions]
    for thing in things:
        said[thing.name] = [thing.name.replace("_", " "), *thing.aliases]
    heads: dict[str, set[str]] = {}
    fulls: dict[str, set[str]] = {}
    for name, forms in said.items():
        for f in forms:
            fulls.setdefault(" ".join(_tokens(f)), set()).add(name)
            h = _head(f)
            if h and h not in GENERIC:
                heads.setdefault(h, set()).add(name)
    phrases = {}
    for name, forms in said.items():
        ok = [
            f
            for f in forms
            if fulls[" ".join(_tokens(f))] == {name}
            and heads.get(" ".join(_tokens(f)), {name}) == {name}
        ]
        phrases[name] = ok or [name.replace("_", " ")]
    ambiguous = {h: sorted(names) for h, names in heads.items() if len(names) > 1}
    every = {t for forms in said.values() for f in forms for t in _tokens(f)}
    unknown = [u for u in UNKNOWN_PLACES if not set(_tokens(u)) & every]
    return Vocab(
        key=key,
        ref=ref,
        phrases=phrases,
        visible=[o.name for o in smap.objects if o.laser_visible],
        invisible=[o.name for o in smap.objects if not o.laser_visible],
        regions=[r.name for r in smap.regions],
        people=[(p.name, p.id) for p in smap.people],
        ambiguous=ambiguous,
        unknown=unknown,
        shapes={t.name: t.shape for t in things},
    )


STOP_CLEARANCE = 1.0
"""Metres beyond a zone's margin that a stop (goal, via, pick-up) is kept from what is to be
kept away from: closer, the robot could not both stop there and keep clear, and the right
answer would be a question, not the plan the template means."""


def feasible(gold: dict[str, Any], v: Vocab, clearance: float = STOP_CLEARANCE) -> bool:
    """Whether a plan can be carried out as said: no stop object lies within a kept-away
    thing's margin plus ``clearance`` m. Questions are not checked."""
    if gold["clarify"]:
        return True
    stops = [gold["goal"], *gold["via"], gold["pickup"]]
    stops = [s for s in stops if s is not None and s not in v.regions]
    for c in gold["constraints"]:
        zone = v.shapes[c["name"]]
        for stop in stops:
            if v.shapes[stop].distance(zone) < c["margin"] + clearance:
                return False
    return True


# -- templates ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Template:
    """A sentence structure and the roles of its slots.

    Slots: ``{G}`` goal object, ``{R}`` goal room, ``{V1}``.. via points in order, ``{P}``
    the VIP, ``{PU}`` where to pick them up, ``{A}`` an avoided (laser-invisible) thing,
    ``{H}`` the same as a hazard named in a second sentence, ``{K}`` a kept-away object with
    distance ``{D}`` / ``{DN}`` (``{KN}``: kept away, no distance said), ``{AMB}`` an
    ambiguous head noun, ``{UNK}`` a place not on the map, ``{BAD}`` a distance out of range.
    """

    id: str
    task: str
    text: str
    clarify: str | None = None
    """Why the robot must ask: ambiguous, unknown_place, goal_avoided, bad_distance."""
    same: str = ""
    """``"GA"``: the avoided thing is the goal; ``"GK"``: the kept-away thing is the goal."""
    misspell: bool = False


DEV_TEMPLATES = (
    Template("D01", "goto", "$please$go the {G}."),
    Template("D02", "goto", "$please$go the {G} $via the {V1}."),
    Template("D03", "goto", "$please$go the {G} via the {V1} and then the {V2}."),
    Template("D04", "goto", "$go the {G} after passing the {V1} and then the {V2}."),
    Template("D05", "goto", "First $go the {V1}, then the {V2}, and finally the {G}."),
    Template("D06", "goto", "$please$go the {G} and $avoid."),
    Template("D07", "goto", "$please$go the {G}, and $keep."),
    Template("D08", "goto", "$please$go the {G}. $hazard"),
    Template("D09", "goto", "Please $go the {G}. $hazard And $keep."),
    Template("D10", "goto", "$please$go the {R}."),
    Template("D11", "goto", "$please$go the {G}.", misspell=True),
    Template("D12", "goto", "$please$go the {AMB}.", clarify="ambiguous"),
    Template("D13", "goto", "$please$go the {UNK}.", clarify="unknown_place"),
    Template("D14", "goto", "$go the {G} but $avoid.", clarify="goal_avoided", same="GA"),
    Template("D15", "goto", "$go the {G} and $keep.", clarify="goal_avoided", same="GK"),
    Template(
        "D16", "goto", "$go the {G} and keep {BAD} away from the {K}.", clarify="bad_distance"
    ),
    Template("D17", "goto", "$go the {G} $via the {V1}, and $avoid."),
    Template("D18", "guide", "$please$guideverb {P} to the {AMB}.", clarify="ambiguous"),
    Template("D20", "guide", "$please$guide."),
    Template("D21", "guide", "$please$guideverb {P} to the {G} from the {PU}."),
    Template("D22", "guide", "Meet {P} at the {PU} and $them to the {G}."),
    Template("D23", "guide", "$please$guideverb {P}, who is at the {PU}, to the {G}."),
    Template("D24", "guide", "$guide via the {V1}, and $keep."),
    Template("D25", "guide", "$please$guide. $hazard"),
    Template("D26", "guide", "$please$guideverb {P} to the {R}."),
    Template("D27", "guide", "$guide and $avoid."),
    Template("D28", "guide", "$please$guideverb {P} to the {G}, but first stop at the {V1}."),
    Template("D30", "follow", "$please$follow."),
    Template("D31", "follow", "$follow and $avoid."),
    Template("D32", "follow", "$follow, and $keep."),
)
HELDOUT_TEMPLATES = (
    Template("H01", "goto", "I need you at the {G}; pass by the {V1} on the way."),
    Template("H02", "goto", "Before you reach the {G}, stop at the {V1}."),
    Template("H03", "guide", "Could you $guide? On the way, $keep."),
    Template(
        "H04", "guide", "{P} is waiting at the {PU}. Please pick them up and $them to the {G}."
    ),
    Template("H05", "goto", "Mind the {A} and $go the {G}."),
    Template("H06", "goto", "Your destination is the {G}; $avoid and $keep."),
    Template("H07", "goto", "Start at the {V1}, continue to the {V2} and end at the {G}."),
    Template("H08", "goto", "Where's the {AMB}? Take me there.", clarify="ambiguous"),
    Template("H09", "follow", "Stay behind {P} the whole time, and $near."),
    Template("H10", "guide", "Get {P} from the {PU} and drop them off at the {G}."),
    Template(
        "H11",
        "goto",
        "The {G} is where I want you. The {H} on the floor is slippery, so stay off it.",
    ),
    Template("H12", "goto", "Please head into the {R}, keeping a {DN} distance from the {K}."),
    Template(
        "H13", "goto", "I'd like to visit the {UNK}, can you take me?", clarify="unknown_place"
    ),
    Template(
        "H14", "guide", "{P} needs to get to the {AMB}; please $them there.", clarify="ambiguous"
    ),
)


def _expand(text: str, rng: random.Random) -> str:
    """Expand ``$nonterminals`` (recursively) with random phrasings."""
    for _ in range(8):
        new = re.sub(r"\$([a-z]+)", lambda m: rng.choice(GRAMMAR[m.group(1)]), text)
        if new == text:
            break
        text = new
    return text


def _misspell(phrase: str) -> str | None:
    for right, wrong in MISSPELLINGS.items():
        if re.search(rf"\b{right}\b", phrase):
            return re.sub(rf"\b{right}\b", wrong, phrase)
    return None


def instance(t: Template, v: Vocab, rng: random.Random) -> dict[str, Any] | None:
    """One instruction of template ``t`` on map ``v`` with its gold labels; None when the
    map lacks what the template needs."""
    text = _expand(t.text, rng)
    slots = set(re.findall(r"\{([A-Z0-9]+)\}", text))
    pool = list(v.visible)
    rng.shuffle(pool)
    hidden = list(v.invisible)
    rng.shuffle(hidden)
    fill: dict[str, str] = {}
    gold: dict[str, Any] = {
        "task": t.task,
        "vip": None,
        "goal": None,
        "via": [],
        "pickup": None,
        "constraints": [],
        "clarify": t.clarify is not None,
        "clarify_reason": t.clarify,
        "candidates": [],
    }

    def say(name: str) -> str:
        return rng.choice(v.phrases[name])

    def take() -> str:
        if not pool:
            raise LookupError
        return pool.pop()

    try:
        if "G" in slots:
            if t.same == "GA":
                if not hidden:
                    return None
                gold["goal"] = hidden[0]
            else:
                gold["goal"] = take()
            phrase = say(gold["goal"])
            if t.misspell:
                names = [n for n in v.visible if any(_misspell(p) for p in v.phrases[n])]
                if not names:
                    return None
                gold["goal"] = rng.choice(names)
                phrase = next(m for p in v.phrases[gold["goal"]] if (m := _misspell(p)) is not None)
            fill["G"] = phrase
        if "R" in slots:
            if not v.regions:
                return None
            gold["goal"] = rng.choice(v.regions)
            fill["R"] = say(gold["goal"])
        for i in (1, 2, 3):
            if f"V{i}" in slots:
                gold["via"].append(take())
                fill[f"V{i}"] = say(gold["via"][-1])
        if "P" in slots:
            name, pid = rng.choice(v.people)
            gold["vip"] = pid
            fill["P"] = rng.choice([name, name, f"VIP{pid:02d}", f"VIP {pid}", f"person {pid}"])
        if "PU" in slots:
            gold["pickup"] = take()
            fill["PU"] = say(gold["pickup"])
        for slot in ("A", "H"):
            if slot in slots:
                if t.same == "GA":
                    avoided = gold["goal"]
                elif hidden:
                    avoided = hidden.pop()
                else:
                    return None
                gold["constraints"].append(
                    {"kind": "potential_obstacle", "name": avoided, "margin": 0.0}
                )
                # "a wet floor on the floor" reads badly: a hazard sentence names it otherwise.
                hazard = [p for p in v.phrases[avoided] if "floor" not in p] or v.phrases[avoided]
                fill[slot] = rng.choice(hazard) if slot == "H" else say(avoided)
        if slots & {"K", "KN"} or "BAD" in slots:
            kept = gold["goal"] if t.same == "GK" else take()
            if "BAD" in slots:
                words, metres = rng.choice(BAD_DISTANCES)
                fill["BAD"] = words
                assert metres > MAX_MARGIN
            else:
                metres = rng.choice(MARGINS) if "K" in slots else DEFAULT_SAFETY_MARGIN
                fill["D"] = distance_phrase(rng, metres)
                fill["DN"] = compact_distance(rng, metres)
            gold["constraints"].append({"kind": "safety_zone", "name": kept, "margin": metres})
            fill["K"] = fill["KN"] = say(kept)
        if "AMB" in slots:
            if not v.ambiguous:
                return None
            head = rng.choice(sorted(v.ambiguous))
            fill["AMB"] = head
            gold["candidates"] = list(v.ambiguous[head])
        if "UNK" in slots:
            fill["UNK"] = rng.choice(v.unknown)
            gold["mention"] = fill["UNK"]
    except LookupError:
        return None
    if t.task == "follow":
        gold["goal"] = None
    sentence = text.format(**{s: fill.get(s, "") for s in slots | {"D", "DN"}})
    sentence = re.sub(r"\s+", " ", sentence).strip()
    # "chair 1", not "the chair 1"; a request ends its first sentence with a question mark.
    sentence = re.sub(r"\bthe ([a-z]+ [0-9]+)\b", r"\1", sentence)
    sentence = sentence[0].upper() + sentence[1:]
    if re.match(r"(Could|Can) you\b", sentence):
        sentence = re.sub(r"\.(?=\s|$)", "?", sentence, count=1)
    return {"template": t.id, "map": v.ref, "text": sentence, "gold": gold}


def _rng(seed: int, *parts: str) -> random.Random:
    return random.Random(seed * 1_000_003 + zlib.crc32("/".join(parts).encode()))


def generate(seed: int = SEED) -> dict[str, list[dict[str, Any]]]:
    """The three generated splits; the same seed gives the same lines."""
    plan: dict[str, tuple[tuple[Template, ...], tuple[str, ...]]] = {
        "dev": (DEV_TEMPLATES, DEV_MAPS),
        "heldout_templates": (HELDOUT_TEMPLATES, DEV_MAPS),
        "heldout_map": (DEV_TEMPLATES, (HELDOUT_MAP,)),
    }
    vocabs = {k: vocab(k) for k in MAPS}
    out: dict[str, list[dict[str, Any]]] = {}
    for split, (templates, maps) in plan.items():
        lines: list[dict[str, Any]] = []
        seen: set[tuple[str, str]] = set()
        for key in maps:
            for t in templates:
                rng = _rng(seed, split, key, t.id)
                made = 0
                for _ in range(PER_TEMPLATE[split] * 4):
                    if made >= PER_TEMPLATE[split]:
                        break
                    line = instance(t, vocabs[key], rng)
                    if line is None:
                        break
                    if not feasible(line["gold"], vocabs[key]):
                        continue
                    if (line["map"], line["text"].lower()) in seen:
                        continue
                    seen.add((line["map"], line["text"].lower()))
                    lines.append(line)
                    made += 1
        out[split] = [{"id": f"{split}-{i:04d}", **line} for i, line in enumerate(lines)]
    return out


def write(out_dir: Path = OUT, seed: int = SEED) -> dict[str, int]:
    """Write the generated splits as JSONL; returns the line count per file."""
    out_dir.mkdir(parents=True, exist_ok=True)
    counts = {}
    for split, lines in generate(seed).items():
        path = out_dir / f"{split}.jsonl"
        path.write_text("".join(json.dumps(line, ensure_ascii=False) + "\n" for line in lines))
        counts[path.name] = len(lines)
    return counts


def map_ref_path(ref: str) -> str | Path:
    """How to load a corpus line's map: a built-in name as it is, a path from the repo root."""
    return ref if "/" not in ref and not ref.endswith((".yaml", ".yml")) else ROOT / ref


def load_jsonl(
    path: Path, check: Callable[[dict[str, Any]], None] | None = None
) -> list[dict[str, Any]]:
    """The lines of a corpus file (one JSON object per line)."""
    lines = []
    for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if raw.strip():
            try:
                line = json.loads(raw)
            except json.JSONDecodeError as exc:
                raise ValueError(f"{path}:{n}: not JSON ({exc.msg})") from exc
            if not isinstance(line, dict) or not {"text", "map", "gold"} <= set(line):
                raise ValueError(f"{path}:{n}: expected an object with text, map and gold")
            gold = line["gold"]
            if not isinstance(gold, dict) or not set(gold) >= GOLD_KEYS:
                raise ValueError(f"{path}:{n}: gold must have {', '.join(sorted(GOLD_KEYS))}")
            if not isinstance(line["text"], str) or not isinstance(line["map"], str):
                raise ValueError(f"{path}:{n}: text and map must be strings")
            if check is not None:
                check(line)
            lines.append(line)
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--out", type=Path, default=OUT, help="folder for the JSONL files")
    args = ap.parse_args()
    for name, n in write(args.out, args.seed).items():
        print(f"{name}: {n} instructions")


if __name__ == "__main__":
    main()
