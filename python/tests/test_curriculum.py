"""vertiwheel.curriculum: vw train's threshold curriculum for drivers outside Rust."""

from __future__ import annotations

import json

import pytest

from vertiwheel import ConfigError
from vertiwheel.curriculum import Curriculum


def test_defaults_are_vw_trains() -> None:
    c = Curriculum()
    assert (c.window, tuple(c.thresholds), c.max_stage_fraction) == (50, (0.8, 0.75, 0.65), 0.2)
    assert c.stage == 1 and c.success_rate() is None


def test_promotes_only_on_a_full_window_at_the_threshold() -> None:
    c = Curriculum(window=10, max_stage_fraction=None)
    assert not c.update(6, 6), "6 episodes do not fill a window of 10"
    assert not c.update(4, 1), "7 of 10 is below 0.8"
    assert c.success_rate() == pytest.approx(0.7)
    assert c.update(10, 8), "the newest 10 episodes: 8 of 10"
    assert c.stage == 2 and c.success_rate() is None, "the window restarts on the new stage"
    assert not c.update(10, 7), "stage 2 needs 0.75"
    assert c.update(10, 8) and c.stage == 3
    assert c.update(20, 13) and c.stage == 4, "0.65 leaves stage 3"
    assert not c.update(10, 10) and c.stage == 4, "the last stage is kept"


def test_the_window_is_made_of_whole_recent_iterations() -> None:
    c = Curriculum(window=10, max_stage_fraction=None)
    c.update(10, 0)
    # The newest iteration alone fills the window: the old failures no longer count.
    assert c.update(12, 10)


def test_promotes_when_the_stage_budget_is_spent() -> None:
    c = Curriculum(window=50, total_iterations=10)
    assert not c.update(0, 0)
    assert c.update(0, 0), "20 % of 10 iterations"
    assert c.stage == 2 and c.iterations_at_stage == 0


def test_state_round_trips_through_json() -> None:
    c = Curriculum(window=10, total_iterations=100)
    c.update(5, 4)
    back = Curriculum.from_state(json.loads(json.dumps(c.state_dict())))
    assert back == c
    assert back.update(5, 4) == c.update(5, 4)


@pytest.mark.parametrize(
    "kw",
    [
        {"window": 0},
        {"thresholds": (0.8,)},
        {"thresholds": (0.8, 1.5, 0.5)},
        {"max_stage_fraction": 0.0},
        {"stage": 5},
        {"total_iterations": 0},
    ],
)
def test_bad_settings_are_errors(kw: dict) -> None:
    with pytest.raises(ConfigError):
        Curriculum(**kw)


def test_bad_counts_are_errors() -> None:
    with pytest.raises(ConfigError, match="successes"):
        Curriculum().update(3, 4)
