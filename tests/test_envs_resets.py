"""Random resets on a cramped map: redrawn when they do not fit, then a clear ResetError."""

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import lim2n  # noqa: F401
from lim2n.envs import NavEnv, ResetError

# A 6 x 4 m two-room flat: a 0.8 m door in the middle wall, a bed and a sofa. With many
# random squares the door or a room's free space is often cut, so a goal 3 m away from
# the start is often out of reach on a seed's first layout.
TWO_ROOM_FLAT = """\
name: two_room_flat
size: [6.0, 4.0]
walls:
  - [[3.0, 0.0], [3.0, 1.6]]
  - [[3.0, 2.4], [3.0, 4.0]]
objects:
  - {name: bed, center: [5.0, 3.4], size: [1.6, 1.0]}
  - {name: sofa, center: [1.0, 0.5], size: [1.6, 0.8]}
"""

SEEDS = range(40)


@pytest.fixture
def flat(tmp_path: Path) -> str:
    path = tmp_path / "two_room_flat.yaml"
    path.write_text(TWO_ROOM_FLAT)
    return str(path)


def crowded(flat: str, **world: Any) -> dict[str, Any]:
    return {"world": {"map": flat, "num_squares": 10, "num_segments": 6, **world}}


def episode(env: NavEnv, seed: int | None) -> tuple[Any, ...]:
    obs, info = env.reset(seed=seed)
    return (
        obs["scan"].copy(),
        obs["goal"].copy(),
        tuple(info["pose"]),
        env.world.layout.segments.copy(),
        env.crowd.positions.copy(),
    )


def same(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_first_layouts_often_do_not_fit(flat: str) -> None:
    # Without redraws many of these seeds fail: what the redraws below have to fix.
    env = NavEnv(crowded(flat))
    env.reset_attempts = 1
    failed = 0
    for seed in SEEDS:
        try:
            env.reset(seed=seed)
        except ResetError:
            failed += 1
    assert failed >= 5


def test_every_seed_resets_and_stays_deterministic(flat: str) -> None:
    env, again = NavEnv(crowded(flat)), NavEnv(crowded(flat))
    for seed in SEEDS:
        first = episode(env, seed)
        assert env.world.is_free(env.robot.position, env.robot.radius)
        assert env.world.is_free(env.goal, env.robot.radius)
        assert np.hypot(*(env.goal - env.robot.position)) >= 3.0
        assert same(first, episode(env, seed))
        assert same(first, episode(again, seed))
    # Unseeded resets after a seed redraw as well, and keep going.
    for _ in range(20):
        env.reset()


def test_a_first_draw_that_fits_is_the_episode_of_one_draw(flat: str) -> None:
    # Redraws take nothing from the generator before they are needed: a seed whose first
    # layout fits gives the same episode as an env that never redraws.
    once, redraws = NavEnv(crowded(flat)), NavEnv(crowded(flat))
    once.reset_attempts = 1
    fitted = 0
    for seed in SEEDS:
        try:
            one = episode(once, seed)
        except ResetError:
            continue
        fitted += 1
        assert same(one, episode(redraws, seed))
    assert fitted >= 5


def test_gym_make_resets_on_the_flat(flat: str) -> None:
    env = gym.make("lim2n/Nav-v0", config=crowded(flat))
    for seed in range(10):
        env.reset(seed=seed)
        for _ in range(5):
            env.step(env.action_space.sample())
    env.close()


def count_draws(env: NavEnv, monkeypatch: pytest.MonkeyPatch) -> list[None]:
    """A list that grows by one each time ``env`` draws a layout (``World.reset``)."""
    draws: list[None] = []
    reset = env.world.reset

    def counted(*args: Any, **kwargs: Any) -> Any:
        draws.append(None)
        return reset(*args, **kwargs)

    monkeypatch.setattr(env.world, "reset", counted)
    return draws


def test_impossible_config_raises_after_bounded_draws(
    flat: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The flat's diagonal is 7.2 m: no goal is ever 10 m from the start.
    env = NavEnv(crowded(flat, start_goal_min_distance=10.0))
    draws = count_draws(env, monkeypatch)
    with pytest.raises(ResetError) as caught:
        env.reset(seed=400052)
    assert len(draws) == env.reset_attempts == 20
    message = str(caught.value)
    for part in ("'two_room_flat'", "seed 400052", "the goal", "world.start_goal_min_distance"):
        assert part in message
    assert isinstance(caught.value, RuntimeError)


def test_unseeded_and_later_resets_say_so(flat: str) -> None:
    env = NavEnv(crowded(flat, start_goal_min_distance=10.0))
    env.reset_attempts = 2
    with pytest.raises(ResetError, match="an unseeded reset"):
        env.reset()
    with pytest.raises(ResetError, match="for seed 3:"):
        env.reset(seed=3)
    with pytest.raises(ResetError, match="reset 1 after seed 3"):
        env.reset()


def test_a_map_too_small_for_the_robot_names_the_start(tmp_path: Path) -> None:
    path = tmp_path / "closet.yaml"
    path.write_text("name: closet\nsize: [0.5, 0.5]\nobjects: []\n")
    env = NavEnv({"world": {"map": str(path)}})
    with pytest.raises(ResetError, match=r"the start on map 'closet' \(0\.5 x 0\.5 m\) for seed 1"):
        env.reset(seed=1)


def test_a_pinned_start_that_is_not_free_fails_at_once(
    flat: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = NavEnv(crowded(flat))
    draws = count_draws(env, monkeypatch)
    # On the middle wall.
    with pytest.raises(ValueError, match=r"reset option start=.*is not free space"):
        env.reset(seed=0, options={"start": [3.0, 0.8, 0.0]})
    assert len(draws) == 1
