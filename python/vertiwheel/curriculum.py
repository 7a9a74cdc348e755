"""The threshold curriculum of ``vw train`` for trainers outside Rust (RLlib's driver).

The rule is ``vw_rl``'s threshold mode (crates/vw_rl/src/curriculum.rs, defaults from
its ``CurriculumConfig``): start on stage 1; after an iteration, move to the next stage
when the success rate over the latest ``window`` episodes that ended on the current
stage reaches that stage's threshold, or when ``max_stage_fraction`` of the run's
iterations have been spent on it; the last stage is kept to the end.

Two differences, both because a distributed trainer reports counts per iteration, not
an ordered list of episodes: the window is made of whole iterations (the newest
iterations whose episodes add up to at least ``window``), and there is no replay of
easier stages (every env runner drives the current stage).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any, Deque, Dict, Optional, Sequence, Tuple

from . import _core

#: ``vw_rl``'s defaults (``CurriculumConfig::default``, also the bundled policy's run).
DEFAULT_WINDOW = 50
DEFAULT_THRESHOLDS = (0.8, 0.75, 0.65)
DEFAULT_MAX_STAGE_FRACTION = 0.2


@dataclass
class Curriculum:
    """Which stage to drive, from the outcomes of the episodes on it.

    Args:
        stages: number of curriculum stages (4).
        window: episodes the success rate is taken over.
        thresholds: success rate to leave stage ``k`` (one per stage but the last).
        max_stage_fraction: also leave a stage after this fraction of
            ``total_iterations`` spent on it (None: thresholds only).
        total_iterations: the run's planned iterations (for ``max_stage_fraction``).
    """

    stages: int = 4
    window: int = DEFAULT_WINDOW
    thresholds: Sequence[float] = DEFAULT_THRESHOLDS
    max_stage_fraction: Optional[float] = DEFAULT_MAX_STAGE_FRACTION
    total_iterations: int = 1
    stage: int = 1
    iterations_at_stage: int = 0
    changes: int = 0
    #: ``(episodes, successes)`` of the recent iterations on the current stage.
    recent: Deque[Tuple[int, int]] = field(default_factory=deque)

    def __post_init__(self) -> None:
        if self.stages < 1:
            raise _core.ConfigError(f"stages must be >= 1, got {self.stages}")
        if self.window < 1:
            raise _core.ConfigError(f"window must be >= 1, got {self.window}")
        if len(self.thresholds) + 1 < self.stages:
            raise _core.ConfigError(
                f"thresholds {list(self.thresholds)} need one value per stage except the last "
                f"({self.stages - 1})"
            )
        if any(not 0.0 <= t <= 1.0 for t in self.thresholds):
            raise _core.ConfigError(f"thresholds must lie in [0, 1], got {list(self.thresholds)}")
        f = self.max_stage_fraction
        if f is not None and not 0.0 < f <= 1.0:
            raise _core.ConfigError(f"max_stage_fraction must be in (0, 1] or None, got {f}")
        if not 1 <= self.stage <= self.stages:
            raise _core.ConfigError(f"stage must be in 1..{self.stages}, got {self.stage}")
        if self.total_iterations < 1:
            raise _core.ConfigError(f"total_iterations must be >= 1, got {self.total_iterations}")
        self.recent = deque(self.recent)

    def success_rate(self) -> Optional[float]:
        """The rate over the window (None before any episode ended on this stage)."""
        episodes, successes = self._window()
        return None if episodes == 0 else successes / episodes

    def _window(self) -> Tuple[int, int]:
        episodes = successes = 0
        for e, s in reversed(self.recent):
            episodes, successes = episodes + e, successes + s
            if episodes >= self.window:
                break
        return episodes, successes

    def update(self, episodes: int, successes: int) -> bool:
        """Records one iteration's episodes that ended on the current stage (and how
        many reached the goal); returns whether the stage moved."""
        if episodes < 0 or not 0 <= successes <= episodes:
            raise _core.ConfigError(
                f"an iteration needs 0 <= successes <= episodes, got {successes} of {episodes}"
            )
        self.iterations_at_stage += 1
        if episodes:
            self.recent.append((episodes, successes))
        if self.stage >= self.stages:
            return False
        f = self.max_stage_fraction
        out_of_time = f is not None and self.iterations_at_stage >= f * self.total_iterations
        covered, won = self._window()
        passed = covered >= self.window and won / covered >= self.thresholds[self.stage - 1]
        if not (out_of_time or passed):
            return False
        self.stage += 1
        self.changes += 1
        self.iterations_at_stage = 0
        self.recent.clear()
        return True

    def state_dict(self) -> Dict[str, Any]:
        """Everything needed to continue (JSON-serialisable)."""
        return {
            "stages": self.stages,
            "window": self.window,
            "thresholds": list(self.thresholds),
            "max_stage_fraction": self.max_stage_fraction,
            "total_iterations": self.total_iterations,
            "stage": self.stage,
            "iterations_at_stage": self.iterations_at_stage,
            "changes": self.changes,
            "recent": [list(r) for r in self.recent],
        }

    @classmethod
    def from_state(cls, state: Dict[str, Any]) -> "Curriculum":
        """The curriculum ``state_dict`` wrote."""
        state = dict(state)
        state["recent"] = deque(tuple(r) for r in state.get("recent", []))
        state["thresholds"] = tuple(state["thresholds"])
        return cls(**state)
