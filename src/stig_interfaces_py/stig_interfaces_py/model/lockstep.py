"""The lockstep's bookkeeping, on both sides of a round. Pure Python and
numpy, with an injectable clock, so it is unit-tested without ROS.

The asking side (the world for poses, the supervisor for reports) opens a
round for the drones it asks, takes answers as they come, asks again for
the ones still missing after `resend_after_s` (or `resend_after_ticks`
ticks' time, if ticks take longer), and declares lost the ones still silent
`drone_timeout_s` after the round's loss clock started. The answering side
(a drone host) collects its drones' inputs for a tick and, `hold_up_s` after
the first of them came, gives up on the ones still missing.

None of these delays decides a healthy run's result: a repeated question
gets the same answer, and no drone is lost while it answers. They only
bound how long a fault (a dead or frozen process) holds the others up, and
are settings (config section `lockstep`) whose defaults hold on a machine
several times slower than the ones the project was measured on.

A healthy run stays so only while a lost message is asked again well
before anyone gives up on it: the host's hold-up and the loss timeout must
stay longer than the resend interval. When ticks are slow (thousands of
drones, or a slow machine) the resend interval grows with them
(`resend_after_ticks`), so the other two grow in proportion
(LockstepSettings.scale): at N = 3000 on a slow machine a tick took 0.7
s, the world asked again after 2.8 s, and a host that gave up after the
fixed 2.5 s dropped drones that were only waiting for the repeat.
"""

import time
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LockstepSettings:
    """Config section `lockstep` (units and reasons there)."""

    resend_after_s: float
    resend_after_ticks: float
    drone_timeout_s: float
    hold_up_s: float
    startup_timeout_s: float

    @classmethod
    def from_config(cls, config: dict) -> "LockstepSettings":
        return cls(**config["lockstep"])

    def scale(self, tick_wall_s: float) -> float:
        """By how much every delay is stretched when a tick takes
        `tick_wall_s` (a moving average): 1 while the resend interval is
        resend_after_s, else its ratio to it, so that the hold-up and the
        loss timeout keep their proportions to the resend interval."""
        return max(1.0, self.resend_after_ticks * tick_wall_s / self.resend_after_s)


class AskRound:
    """The asking side of a round: which drones still owe an answer, when to
    ask them again, when to give up on them."""

    def __init__(self, drones: int, settings: LockstepSettings, clock=time.monotonic):
        self.settings = settings
        self.clock = clock
        self.pending = np.zeros(drones, dtype=bool)
        self.count = 0
        self.open = False
        self.resends = 0  # rounds in which a late answer was asked for again
        self.tick_wall_s = 0.0  # moving average of a healthy round's wall time
        self._asked_at = self._resent_at = 0.0
        self._loss_clock_from = None

    def start(self, asked: np.ndarray, loss_clock: bool = True) -> None:
        """Opens a round for the drones `asked` (indices). The loss clock runs
        from now, or, with loss_clock False, from the round's first answer
        (for a side that cannot tell whether its question has reached anyone
        before someone answers)."""
        self.pending[:] = False
        self.pending[asked] = True
        self.count = len(asked)
        self.open = True
        self._asked_at = self._resent_at = self.clock()
        self._loss_clock_from = self._asked_at if loss_clock else None

    def take(self, ids: np.ndarray) -> np.ndarray:
        """Registers answers from drones `ids`; returns those that were
        still owed (a repeat or a stray answer is not)."""
        ids = ids[self.pending[ids]]
        if len(ids):
            self.pending[ids] = False
            self.count -= len(ids)
            if self._loss_clock_from is None:
                self._loss_clock_from = self.clock()
        return ids

    @property
    def complete(self) -> bool:
        return self.open and self.count == 0

    def close(self) -> None:
        """Ends the round; one that needed no second asking updates tick_wall_s.
        Counting the waits for repeats fed back: at N = 3000, with a signal
        lost on every other tick, each wait stretched the next one."""
        self.open = False
        if self._resent_at == self._asked_at:
            self.tick_wall_s += 0.1 * (self.clock() - self._asked_at - self.tick_wall_s)

    @property
    def resend_after_s(self) -> float:
        return self.settings.resend_after_s * self.settings.scale(self.tick_wall_s)

    @property
    def drone_timeout_s(self) -> float:
        return self.settings.drone_timeout_s * self.settings.scale(self.tick_wall_s)

    def due(self) -> tuple[str, np.ndarray] | None:
        """What the watchdog must do now: ("lose", drones) silent too long,
        ("ask", drones) to ask again, or None."""
        if not self.open or self.count == 0:
            return None
        now = self.clock()
        if (
            self._loss_clock_from is not None
            and now - self._loss_clock_from > self.drone_timeout_s
        ):
            silent = np.flatnonzero(self.pending)
            self.pending[:] = False
            self.count = 0
            return "lose", silent
        if now - self._resent_at > self.resend_after_s:
            self._resent_at = now
            self.resends += 1
            return "ask", np.flatnonzero(self.pending)
        return None


class Collect:
    """The answering side: a host's inputs for one tick, one per drone row."""

    def __init__(self, rows: int, settings: LockstepSettings, clock=time.monotonic):
        self.has = np.zeros(rows, dtype=bool)
        self.settings = settings
        self.clock = clock
        # moving average of the time from one tick's first input to the next's
        self.tick_wall_s = 0.0
        self._first_at = None
        self._previous_first_at = None

    def add(self, row: int) -> bool:
        """Registers row's input; False if it already had one this tick."""
        if self.has[row]:
            return False
        self.has[row] = True
        if self._first_at is None:
            self._first_input()
        return True

    def add_all(self, rows: np.ndarray) -> None:
        """Registers the inputs of `rows`, none of which has one this tick."""
        self.has[rows] = True
        if self._first_at is None and len(rows):
            self._first_input()

    def _first_input(self) -> None:
        self._first_at = self.clock()
        if self._previous_first_at is not None:
            gap = self._first_at - self._previous_first_at
            self.tick_wall_s += 0.1 * (gap - self.tick_wall_s)
        self._previous_first_at = self._first_at

    def discard(self, rows: np.ndarray) -> None:
        """Forgets rows' inputs (found malformed): they are waited for again."""
        self.has[rows] = False

    @property
    def hold_up_s(self) -> float:
        """How long after the tick's first input the rows still missing hold the others up."""
        return self.settings.hold_up_s * self.settings.scale(self.tick_wall_s)

    def late(self) -> bool:
        """Whether hold_up_s have passed since the tick's first input came."""
        return self._first_at is not None and self.clock() - self._first_at >= self.hold_up_s

    def reset(self) -> None:
        self.has[:] = False
        self._first_at = None
