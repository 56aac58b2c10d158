"""Map files fuzzed: every file is either a sound map or a MapError naming the file; and the
files the issue found (binary, UTF-16, an alias bomb, deep nesting, duplicate names, a
zero-length wall, NaN, a map too big, bad images), one test each."""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from lim2n.config import ConfigError
from lim2n.envs import occupancy
from lim2n.envs.occupancy import GridError
from lim2n.envs.static_map import MapError, StaticMap
from lim2n.errors import InputError

NAV2 = Path(__file__).parent / "data" / "nav2"


def load(text: str | bytes, name: str = "map.yaml", folder: Path | None = None) -> StaticMap:
    """``StaticMap.load`` of a file holding ``text``; a refusal must name the file."""
    with tempfile.TemporaryDirectory() as tmp:
        path = (folder or Path(tmp)) / name
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text, encoding="utf-8")
        try:
            return StaticMap.load(path)
        except InputError as exc:
            assert isinstance(exc, MapError), repr(exc)
            assert str(path) in str(exc), str(exc)
            assert len(str(exc)) < 1000, "a message is a readable line, not a dump of the file"
            raise


def sound(m: StaticMap) -> None:
    """What a loaded map promises: a finite rectangle at most 200 m a side, everything on it
    inside it, walls without zero-length pieces, distinct names."""
    x0, y0, x1, y1 = m.bounds
    assert all(math.isfinite(v) for v in m.bounds)
    assert 0 < m.width <= 200 and 0 < m.height <= 200
    for pts in [*m.walls, *(o.polygon for o in m.objects), *(r.polygon for r in m.regions)]:
        assert np.all(np.isfinite(pts))
        assert np.all((pts >= (x0 - 1e-6, y0 - 1e-6)) & (pts <= (x1 + 1e-6, y1 + 1e-6)))
    for w in m.walls:
        assert np.all(np.any(w[1:] != w[:-1], axis=1))
    names = [t.name for t in (*m.objects, *m.regions)]
    assert len(names) == len(set(names))
    ids = [p.id for p in m.people]
    assert len(ids) == len(set(ids))
    assert np.all(np.isfinite(m.segments()))


def load_or_refuse(text: str | bytes) -> None:
    try:
        m = load(text)
    except InputError:
        return
    sound(m)


scalar = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
)
coordinate = st.one_of(st.floats(-1, 12), st.integers(-1, 12), scalar)
point = st.one_of(st.lists(coordinate, min_size=2, max_size=2), st.lists(coordinate, max_size=3))
junk = st.recursive(
    scalar,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)
entry = st.fixed_dictionaries(
    {},
    optional={
        "name": st.one_of(st.sampled_from(["sofa", "bed", "kitchen"]), junk),
        "center": point,
        "size": point,
        "yaw": coordinate,
        "polygon": st.lists(point, max_size=5),
        "aliases": st.one_of(st.lists(st.text(max_size=3), max_size=2), junk),
        "laser_visible": st.one_of(st.booleans(), junk),
        "colour": junk,
    },
)
map_document = st.fixed_dictionaries(
    {},
    optional={
        "name": st.one_of(st.text(max_size=5), junk),
        "size": st.one_of(point, st.sampled_from([[10, 8], [250, 1], [0, 1]])),
        "walls": st.one_of(st.lists(st.lists(point, max_size=4), max_size=3), junk),
        "objects": st.one_of(st.lists(entry, max_size=3), junk),
        "regions": st.one_of(st.lists(entry, max_size=2), junk),
        "people": st.one_of(
            st.lists(
                st.fixed_dictionaries(
                    {"id": st.one_of(st.integers(-1, 3), junk)},
                    optional={"name": st.one_of(st.sampled_from(["Robin", "Alex"]), junk)},
                ),
                max_size=3,
            ),
            junk,
        ),
        "resolution": junk,
        "occupancy": junk,
        "unknown_key": junk,
    },
)


@given(doc=map_document)
def test_a_map_document_loads_soundly_or_is_refused_naming_the_file(doc: dict[str, Any]) -> None:
    load_or_refuse(yaml.safe_dump(doc))


# Sound-looking maps: coordinates on a 10 x 8 m floor, names from a small pool (so some are
# used twice), walls whose points sometimes repeat; most load.
on_floor = st.tuples(st.integers(0, 10), st.integers(0, 8)).map(list)
name = st.sampled_from(["sofa", "bed", "desk", "lamp", "rug", "kitchen", "hall"])
thing = st.fixed_dictionaries(
    {"name": name, "center": on_floor, "size": st.sampled_from([[1, 1], [0.5, 2], [0, 1]])},
    optional={"yaw": st.floats(-4, 4), "aliases": st.lists(st.text(max_size=3), max_size=2)},
)
sound_map_document = st.fixed_dictionaries(
    {},
    optional={
        "name": st.text(max_size=6),
        "size": st.sampled_from([[10, 8], [12, 9], [4, 4], [201, 8]]),
        "walls": st.lists(st.lists(on_floor, min_size=2, max_size=4), max_size=3),
        "objects": st.lists(
            st.one_of(
                thing,
                st.fixed_dictionaries(
                    {"name": name, "polygon": st.lists(on_floor, min_size=3, max_size=5)},
                    optional={"laser_visible": st.booleans()},
                ),
            ),
            max_size=4,
        ),
        "regions": st.lists(thing, max_size=2),
        "people": st.lists(
            st.fixed_dictionaries(
                {"id": st.integers(0, 3)}, optional={"name": st.sampled_from(["Robin", "Alex"])}
            ),
            max_size=3,
        ),
    },
)


@given(doc=sound_map_document)
def test_a_sound_looking_map_loads_soundly_or_is_refused_naming_the_file(
    doc: dict[str, Any],
) -> None:
    load_or_refuse(yaml.safe_dump(doc))


@given(doc=junk)
def test_any_yaml_document_loads_soundly_or_is_refused_naming_the_file(doc: Any) -> None:
    load_or_refuse(yaml.safe_dump(doc))


@given(raw=st.one_of(st.binary(max_size=200), st.text(max_size=200)))
def test_any_bytes_load_soundly_or_are_refused_naming_the_file(raw: bytes | str) -> None:
    load_or_refuse(raw)


nav2_document = st.fixed_dictionaries(
    {"image": st.one_of(st.just("m.png"), st.just("m.pgm"), junk)},
    optional={
        "resolution": st.one_of(st.sampled_from([0.05, 0.0, -1.0, 1e-9, 30.0]), coordinate),
        "origin": st.one_of(st.lists(coordinate, min_size=2, max_size=3), junk),
        "negate": st.one_of(st.sampled_from([0, 1]), junk),
        "occupied_thresh": st.one_of(st.floats(0, 1), junk),
        "free_thresh": st.one_of(st.floats(0, 1), junk),
        "mode": st.one_of(st.sampled_from(["trinary", "scale", "raw"]), junk),
    },
)
image_bytes = st.one_of(
    st.binary(max_size=64),
    st.builds(lambda body: b"P5\n4 3\n255\n" + body, st.binary(max_size=20)),
    st.builds(lambda body: b"\x89PNG\r\n\x1a\n" + body, st.binary(max_size=40)),
    st.sampled_from([b"P5\n100000 100000\n255\n\x00", b"P2\n2 2\n255\n1 2 3 x\n"]),
)


sound_nav2_document = st.fixed_dictionaries(
    {
        "image": st.sampled_from(["m.png", "m.pgm"]),
        "resolution": st.sampled_from([0.05, 0.1, 0.5, 30.0]),
        "origin": st.builds(lambda x, y: [x, y, 0.0], st.floats(-50, 50), st.floats(-50, 50)),
    },
    optional={
        "negate": st.sampled_from([0, 1]),
        "occupied_thresh": st.floats(0.5, 1),
        "free_thresh": st.floats(0, 0.5),
        "mode": st.sampled_from(["trinary", "scale", "raw"]),
    },
)


@given(doc=st.one_of(sound_nav2_document, nav2_document), image=image_bytes)
def test_a_nav2_map_and_image_load_soundly_or_are_refused_naming_the_file(
    doc: dict[str, Any], image: bytes
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "m.pgm").write_bytes(image)
        Image.fromarray(np.full((6, 8), 254, np.uint8)).save(folder / "m.png")
        try:
            m = load(yaml.safe_dump(doc), folder=folder)
        except InputError:
            return
        sound(m)


# -- the files the issue found ---------------------------------------------------------------


def refused(text: str | bytes, match: str, name: str = "map.yaml") -> str:
    with pytest.raises(MapError, match=match) as caught:
        load(text, name)
    return str(caught.value)


def test_a_binary_file_is_refused_naming_it() -> None:
    refused(bytes(range(256)) * 4, "not UTF-8 text")
    refused(b"\x7fELF\x02\x01\x01\x00" + bytes(100), "not valid YAML", name="map.bin")


def test_a_utf16_file_is_refused_naming_it() -> None:
    refused("name: flat\nsize: [4, 4]\n".encode("utf-16"), "not UTF-8 text")


def test_an_alias_bomb_is_refused_quickly() -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 12)]
    bomb = "\n".join(lines) + "\nname: *a11\nsize: [4, 4]\n"
    began = time.monotonic()
    refused(bomb, "more than 100 aliases")
    assert time.monotonic() - began < 5.0


def bomb(levels: int = 9) -> str:
    """A YAML flow list whose last item shares one list 10^levels times over, in 10 * (levels
    - 1) aliases: under the alias limit, yet fatal to anything that walks it."""
    items = ["&b0 [" + ", ".join(["x"] * 10) + "]"]
    items += [f"&b{i} [" + ", ".join([f"*b{i - 1}"] * 10) + "]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


@pytest.mark.parametrize(
    ("where", "match"),
    [
        ("name: {bomb}\nsize: [4, 4]\n", "name: expected a string"),
        ("size: {bomb}\n", r"size: expected \[x, y\]"),
        ("size: [4, 4]\nresolution: {bomb}\n", "resolution: expected a finite number"),
        ("size: [4, 4]\nwalls: {bomb}\n", r"walls\[0\]\[0\]: expected \[x, y\]"),
        ("size: [4, 4]\noccupancy: {bomb}\n", "occupancy: expected a Nav2 map YAML path"),
        ("size: [4, 4]\npeople: {bomb}\n", r"people\[0\]: expected \{name: str, id: int\}"),
        ("size: [4, 4]\nextra: {bomb}\n", "unknown top-level key 'extra'"),
        (
            "size: [4, 4]\nobjects:\n"
            "  - {{name: t, center: [1, 1], size: [1, 1], aliases: {bomb}}}\n",
            r"objects\[0\] \(t\)\.aliases: expected a list of strings",
        ),
    ],
)  # fmt: skip
def test_an_alias_bomb_under_the_limit_is_refused_without_walking_it(
    where: str, match: str
) -> None:
    began = time.monotonic()
    refused(where.format(bomb=bomb()), match)
    assert time.monotonic() - began < 5.0


def test_deep_nesting_is_refused_naming_the_file() -> None:
    refused("size: " + "[" * 1000 + "]" * 1000 + "\n", "nested more than 64 levels")
    refused("size: " + "{a: " * 1000 + "1" + "}" * 1000 + "\n", "nested")


def test_two_objects_or_regions_or_people_of_one_name_are_refused() -> None:
    two = "size: [4, 4]\nobjects:\n  - {name: t, center: [1, 1], size: [1, 1]}\n"
    refused(two + "  - {name: t, center: [3, 3], size: [1, 1]}\n", "name 't' is used twice")
    regions = "regions:\n  - {name: t, center: [3, 3], size: [1, 1]}\n"
    refused(two + regions, r"regions\[0\]: name 't' is used twice \(.*objects\[0\]\)")
    people = "size: [4, 4]\npeople:\n  - {name: Robin, id: 1}\n"
    refused(people + "  - {name: Alex, id: 1}\n", r"people\[1\]: id 1 is used twice")
    refused(people + "  - {name: Robin, id: 2}\n", r"people\[1\]: name 'Robin' is used twice")
    refused(people + "  - {name: Big, id: 99999999999999}\n", r"people\[1\]\.id: .*0\.\.2147483647")
    refused(people + "  - {name: [Big], id: 2}\n", r"people\[1\]\.name: expected a string")


def test_a_zero_length_wall_is_refused() -> None:
    refused(
        "size: [4, 4]\nwalls:\n  - [[1, 1], [2, 1], [2, 1], [2, 3]]\n",
        r"walls\[0\]\[2\]: point \(2, 1\) repeats the point before it",
    )
    refused("size: [4, 4]\nwalls:\n  - [[1, 1], [1, 1]]\n", "repeats the point")


@pytest.mark.parametrize("bad", [".nan", ".inf", "-.inf", "1e400", "true", "'3'"])
def test_coordinates_must_be_finite_numbers(bad: str) -> None:
    refused(f"size: [4, 4]\nwalls:\n  - [[1, {bad}], [2, 1]]\n", r"walls\[0\]\[0\]: expected a")
    refused(f"size: [4, {bad}]\n", "size: expected a")
    obj = f"size: [4, 4]\nobjects:\n  - {{name: t, center: [1, 1], size: [1, 1], yaw: {bad}}}\n"
    refused(obj, r"objects\[0\] \(t\)\.yaw: expected a")


def test_a_map_over_200_m_a_side_is_refused_with_the_cap() -> None:
    refused("size: [250, 10]\n", "the map is 250 x 10 m; a map may be at most 200 m a side")
    refused("walls:\n  - [[0, 0], [300, 0]]\n  - [[0, 0], [0, 1]]\n", "at most 200 m a side")
    refused("walls:\n  - [[0, 0], [1.0e+9, 0]]\n", "within 100000 of 0")
    refused("name: far\nresolution: nope\nsize: [4, 4]\n", "resolution: expected a finite number")


def nav2_map(folder: Path, image: str = "m.pgm", **fields: Any) -> Path:
    doc = {"image": image, "resolution": 0.05, "origin": [0.0, 0.0, 0.0], **fields}
    path = folder / "m.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_a_corrupt_or_non_image_file_is_refused_naming_it(tmp_path: Path) -> None:
    for i, junk_bytes in enumerate([b"not an image", b"P5\n4 3\n255\n\x00", b"\x89PNG\r\n\x1a\n"]):
        (tmp_path / f"bad{i}.pgm").write_bytes(junk_bytes)
        with pytest.raises(MapError, match=rf"m\.yaml: image .*bad{i}\.pgm.* cannot be read"):
            StaticMap.load(nav2_map(tmp_path, f"bad{i}.pgm"))


def test_an_image_of_too_many_cells_is_refused_from_its_header(tmp_path: Path) -> None:
    # A header claiming 5000 x 5000 pixels and no pixels: refused before decoding.
    (tmp_path / "huge.pgm").write_bytes(b"P5\n5000 5000\n255\n")
    with pytest.raises(MapError, match=r"huge\.pgm.* 5000 x 5000 pixels, more than the"):
        StaticMap.load(nav2_map(tmp_path, "huge.pgm"))


def test_an_image_over_the_byte_cap_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    Image.fromarray(np.full((40, 40), 254, np.uint8)).save(tmp_path / "m.pgm")
    monkeypatch.setattr(occupancy, "MAX_IMAGE_BYTES", 1000)
    with pytest.raises(MapError, match=r"m\.pgm.*1,6\d\d bytes is larger than the 1,000 bytes"):
        StaticMap.load(nav2_map(tmp_path))


def test_a_grid_over_200_m_a_side_or_far_out_is_refused(tmp_path: Path) -> None:
    Image.fromarray(np.full((10, 100), 254, np.uint8)).save(tmp_path / "m.pgm")
    with pytest.raises(MapError, match=r"m\.yaml: the grid is 210 x 21 m .*at most 200 m a side"):
        StaticMap.load(nav2_map(tmp_path, resolution=2.1))
    with pytest.raises(MapError, match=r"m\.yaml: origin must be finite and within 100000 m"):
        StaticMap.load(nav2_map(tmp_path, origin=[1e12, 0.0, 0.0]))
    with pytest.raises(MapError, match=r"m\.yaml: resolution must be >= 0\.001 m"):
        StaticMap.load(nav2_map(tmp_path, resolution=1e-9))


def test_map_errors_are_config_errors_and_input_errors() -> None:
    assert issubclass(MapError, ConfigError) and issubclass(GridError, ConfigError)
    assert issubclass(MapError, InputError)


def test_the_shipped_maps_still_load() -> None:
    for m in (StaticMap.load("apartment"), StaticMap.load(NAV2 / "flat_named.yaml")):
        sound(m)
