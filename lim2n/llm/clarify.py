"""Every clarification question the language layer asks, worded from the semantic map.

The rules backend, the interpreter and the openai backend all ask through these
functions, so a question reads the same whichever found the problem, and each one names
the candidates the user can answer with (the map's places or people).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from lim2n.llm.semantic_map import SemanticMap
from lim2n.llm.words import Role

# -- the candidates --------------------------------------------------------------------


def places(smap: SemanticMap) -> str:
    """The map's places as a list for a question: its regions (rooms), then its objects
    ("kitchen, hallway, fridge, kitchen counter, ..."); a map that names nothing says so."""
    names = [*smap.region_names, *smap.object_names]
    if not names:
        return "none are named on this map (click the goal on the map instead)"
    return ", ".join(smap.spoken_name(n) for n in names)


def people_list(smap: SemanticMap) -> str:
    """The map's people for a question ("Robin (VIP 1), Alex (VIP 2)")."""
    return ", ".join(f"{p.name} (VIP {p.id})" for p in smap.people)


def person(smap: SemanticMap, vip: int) -> str:
    """A person by id, with the name where the map has one ("Robin (VIP 1)", "VIP 5")."""
    p = smap.person_by_id(vip)
    return f"{p.name} (VIP {vip})" if p else f"VIP {vip}"


# -- who -------------------------------------------------------------------------------


def who_question(smap: SemanticMap, verb: str) -> str:
    """Ask which person to follow or guide, naming the candidates."""
    known = people_list(smap)
    return f"Whom should I {verb}? Give a VIP number" + (f" or a name: {known}." if known else ".")


def unknown_person(smap: SemanticMap, name: str, verb: str) -> str:
    """A person the map does not know was named ("follow Sam")."""
    return f"I don't know {name!r}. {who_question(smap, verb)}"


def invalid_vip(smap: SemanticMap, vip: int, verb: str) -> str:
    """The VIP number is out of range (one of a dozen digits or more is not repeated)."""
    said = f"{vip}" if abs(vip) < 10**9 else "That number"
    return f"{said} is not a valid VIP number. {who_question(smap, verb)}"


def which_person(smap: SemanticMap, vips: Iterable[int]) -> str:
    """Several people were named where one is needed."""
    names = " or ".join(person(smap, v) for v in vips)
    return f"Which person do you mean: {names}?"


def what_to_do_with(smap: SemanticMap, who: str) -> str:
    """A person was named with neither a task nor a destination."""
    return (
        f"What should I do with {who}: follow them, or guide them somewhere? "
        f"Places on the map: {places(smap)}."
    )


# -- where -----------------------------------------------------------------------------


def not_on_map(smap: SemanticMap, name: str) -> str:
    """A plan names a place the map does not have."""
    return f"There is no {name!r} on the map. Which of these do you mean: {places(smap)}?"


def unknown_reference(smap: SemanticMap, phrase: str, role: Role) -> str:
    """The instruction refers to a thing not on the map, asked for in the role it had."""
    what = {
        "avoid": "Which object should I keep away from",
        "via": "Which place should I pass",
        "soft_via": "Which place should I stop at",
    }.get(role, "Where should I go")
    return f"I can't find the {phrase} on the map. {what}: {places(smap)}?"


def which_object(smap: SemanticMap, said: str, objects: Iterable[str]) -> str:
    """A reference fits several places ("the chair" with chair 1, chair 2 and the baby
    chair): "Which chair do you mean: chair 1, chair 2 or the baby chair?", in map order."""
    order = {name: k for k, name in enumerate(smap.place_names)}
    names = sorted(dict.fromkeys(objects), key=lambda o: (order.get(o, len(order)), o))
    return f"Which {said} do you mean: {one_of(smap, names)}?"


def one_of(smap: SemanticMap, names: list[str]) -> str:
    """Places as alternatives: "chair 1, chair 2 or the baby chair" (a numbered name takes
    no article)."""
    spoken = [_the(smap.spoken_name(n)) for n in names]
    if len(spoken) <= 2:
        return " or ".join(spoken)
    return ", ".join(spoken[:-1]) + " or " + spoken[-1]


def _the(spoken: str) -> str:
    return spoken if spoken.split()[-1].isdigit() else f"the {spoken}"


def which_destination(smap: SemanticMap, a: str, b: str) -> str:
    """The user gave alternatives ("the sofa or the armchair")."""
    return f"Should I go to the {smap.spoken_name(a)} or to the {smap.spoken_name(b)}?"


def where_to_go(smap: SemanticMap) -> str:
    """No destination at all."""
    return f"Where should I go? Places on the map: {places(smap)}."


def where_after(smap: SemanticMap, last_via: str) -> str:
    """Via points but no goal; ``last_via`` is the canonical name of the last one."""
    return (
        f"Where should I go after the {smap.spoken_name(last_via)}? "
        f"Places on the map: {places(smap)}."
    )


def where_to_guide(smap: SemanticMap, vip: int | None) -> str:
    """A guide task without a destination."""
    whom = f" {person(smap, vip)}" if vip is not None else ""
    return f"Where should I guide{whom} to? Places on the map: {places(smap)}."


GOAL_QUESTIONS = ("Where should I go?", "Where should I go after ", "Where should I guide")
"""How the questions that a goal answers begin (:func:`where_to_go`, :func:`where_after`,
:func:`where_to_guide`)."""


def asks_for_goal(question: str) -> bool:
    """Whether ``question`` asks only for the goal, so that a click on the map or a traced
    route answers it (:func:`lim2n.plan.fuse`); "whom should I follow?" is not such a one."""
    return question.startswith(GOAL_QUESTIONS)


def elsewhere(reason: object) -> str:
    """The function library cannot carry out the plan (no free spot by an object)."""
    return f"{reason}. Where else should I go?"


# -- contradictions and limits ---------------------------------------------------------


def _spoken(smap: SemanticMap | None, name: str) -> str:
    """A place's name as said; a plan checked without its map says its names plainly."""
    return smap.spoken_name(name) if smap is not None else name.replace("_", " ")


def go_and_avoid(smap: SemanticMap | None, name: str) -> str:
    """One place is both a destination and a place to keep away from."""
    return (
        f"You asked me both to go to the {_spoken(smap, name)} and to keep away "
        "from it. Which one should I do?"
    )


def goal_in_hazard(smap: SemanticMap | None, place: str, hazard: str, what: str) -> str:
    """The goal or a via point (``place``) lies on a potential obstacle or inside a safety
    zone (``hazard``) the plan keeps away from; ``what`` is "goal" or "via point"."""
    at, away = _spoken(smap, place), _spoken(smap, hazard)
    return (
        f"The {what} at the {at} is on or too close to the {away}, which you asked me to "
        f"keep away from. Should I go to the {at}, or keep away from the {away}?"
    )


def unreachable(smap: SemanticMap, place: str, xy: tuple[float, float]) -> str:
    """The point planned for ``place`` is inside an obstacle or cut off from the free space."""
    return (
        f"I can't get to the point ({xy[0]:g}, {xy[1]:g}) planned for the "
        f"{smap.spoken_name(place)}: it is blocked or cut off. Where else should I go? "
        f"Places on the map: {places(smap)}."
    )


def place_in_avoided_region(smap: SemanticMap, place: str, region: str) -> str:
    """The goal or a via point lies in a region the plan also keeps out of."""
    return (
        f"The {smap.spoken_name(place)} is in the {smap.spoken_name(region)}, which you asked "
        "me to keep out of. Should I go there, or stay out?"
    )


def margin_too_large(smap: SemanticMap, name: str, margin: float, limit: float) -> str:
    """The margin is out of range (``limit`` is the largest one allowed)."""
    return (
        f"{margin:g} m from the {smap.spoken_name(name)} is more than I can keep "
        f"(at most {limit:g} m). How far should I stay away?"
    )


def bad_margin(smap: SemanticMap, name: str, margin: float, limit: float) -> str:
    """The margin to keep from a place is no number, negative or over ``limit`` m."""
    spoken = smap.spoken_name(name)
    if math.isfinite(margin) and margin > limit:
        return margin_too_large(smap, name, margin, limit)
    if not math.isfinite(margin):
        problem = f"I can't read the distance to keep from the {spoken} as a number"
    else:
        problem = f"A distance can't be negative ({margin:g} m from the {spoken})"
    return f"{problem}. How far should I stay away (0 to {limit:g} m)?"


def bad_distance(
    smap: SemanticMap, value: float, extent: float, limit: float, name: str | None = None
) -> str:
    """A distance in the instruction is no number, negative or longer than the map
    (``extent`` m across); ``name`` is the place it was to be kept from, if any."""
    if math.isnan(value):
        problem = "I can't read that distance as a number"
    elif value < 0:
        problem = f"A distance can't be negative ({value:g} m)"
    elif math.isinf(value):
        problem = f"An endless distance is more than the whole map ({extent:.3g} m across)"
    else:
        problem = f"{value:.3g} m is more than the whole map ({extent:.3g} m across)"
    where = f"from the {smap.spoken_name(name)}" if name else "away, and from what"
    return f"{problem}. How far should I stay {where} (0 to {limit:g} m)?"


def distance_from_what(smap: SemanticMap, value: float) -> str:
    """A distance was given that no object takes ("go to the sofa and keep 30 cm away")."""
    return (
        f"You said {value:g} m, but not from what. Which object should I keep "
        f"{value:g} m away from: {places(smap)}?"
    )


def two_margins(smap: SemanticMap, name: str, a: float, b: float) -> str:
    """Two different distances were given for one place."""
    return (
        f"You gave two distances for the {smap.spoken_name(name)}: {a:g} m and {b:g} m. "
        "Which one should I keep?"
    )


def too_many(limit: int) -> str:
    """More via points or constraints than a plan may hold."""
    return f"That is more than {limit} places or constraints; please split it up."


def unknown_pickup(smap: SemanticMap, phrase: str) -> str:
    """The place to fetch the person from is not on the map."""
    return (
        f"I can't find the {phrase} on the map. Where should I pick the person up: {places(smap)}?"
    )


def who_at(smap: SemanticMap, place: str, verb: str) -> str:
    """A pick-up place was said but not who is there (the map's people have no positions)."""
    known = people_list(smap)
    where = smap.spoken_name(place)
    return f"Who is at the {where}, whom should I {verb}? Give a VIP number" + (
        f" or a name: {known}." if known else "."
    )
