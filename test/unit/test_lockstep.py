"""The lockstep's bookkeeping on a clock the test moves: when a round asks
again and gives up, when a host gives up on a drone, and that the three
keep their order however long a tick takes."""

import numpy as np
import pytest

from stig_interfaces_py.model.config import load_config
from stig_interfaces_py.model.lockstep import AskRound, Collect, LockstepSettings

SETTINGS = LockstepSettings.from_config(load_config("crossing"))


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def run_ticks(round_, collect, clock, ticks, tick_s):
    """Healthy ticks of `tick_s` each: every drone's input comes at the
    tick's start, every answer at its end."""
    for _ in range(ticks):
        round_.start(np.arange(2))
        collect.reset()
        collect.add(0)
        collect.add(1)
        clock.now += tick_s
        round_.take(np.arange(2))
        round_.close()


def test_the_defaults_ask_again_give_up_on_a_drone_and_lose_it_in_that_order():
    s = SETTINGS
    assert s.resend_after_s < s.hold_up_s < s.drone_timeout_s


def test_a_fast_round_asks_again_after_resend_after_s_and_loses_after_drone_timeout_s():
    clock = Clock()
    round_ = AskRound(2, SETTINGS, clock=clock)
    round_.start(np.arange(2))
    round_.take(np.array([0]))
    clock.now += SETTINGS.resend_after_s * 0.99
    assert round_.due() is None
    clock.now += SETTINGS.resend_after_s * 0.02
    action, drones = round_.due()
    assert action == "ask" and drones.tolist() == [1] and round_.resends == 1
    clock.now += SETTINGS.drone_timeout_s
    action, drones = round_.due()
    assert action == "lose" and drones.tolist() == [1] and round_.complete


def test_a_host_measures_its_ticks_and_holds_up_for_hold_up_s_while_they_are_fast():
    clock = Clock()
    round_, collect = AskRound(2, SETTINGS, clock=clock), Collect(2, SETTINGS, clock=clock)
    run_ticks(round_, collect, clock, 50, 0.01)
    assert collect.tick_wall_s == pytest.approx(0.01, rel=0.05)
    assert collect.hold_up_s == SETTINGS.hold_up_s
    assert round_.resend_after_s == SETTINGS.resend_after_s
    collect.reset()
    collect.add(0)
    clock.now += SETTINGS.hold_up_s * 0.99
    assert not collect.late()
    clock.now += SETTINGS.hold_up_s * 0.02
    assert collect.late()


@pytest.mark.parametrize("tick_s", [0.01, 0.1, 0.7, 3.0])
def test_a_lost_signal_is_asked_again_before_its_host_gives_up_however_slow_the_ticks(tick_s):
    """The N = 3000 failure: at 0.7 s a tick the world asked again after
    2.8 s, and the host had given up on the drone after 2.5 s."""
    clock = Clock()
    round_, collect = AskRound(2, SETTINGS, clock=clock), Collect(2, SETTINGS, clock=clock)
    run_ticks(round_, collect, clock, 60, tick_s)
    # The next tick: drone 1's signal is lost, drone 0's comes at once.
    round_.start(np.arange(2))
    collect.reset()
    collect.add(0)
    while round_.due() is None:
        assert not collect.late(), "the host gave up before the world asked again"
        clock.now += tick_s / 100
    collect.add(1)  # the repeat came: the tick goes on with every drone
    assert not collect.late()
    assert round_.resend_after_s < collect.hold_up_s < round_.drone_timeout_s
    ratio = SETTINGS.drone_timeout_s / SETTINGS.resend_after_s
    assert round_.drone_timeout_s / round_.resend_after_s == pytest.approx(ratio)


def test_a_round_that_asked_again_does_not_stretch_the_next_ones():
    """Waits for repeats would feed back into the resend interval."""
    clock = Clock()
    round_, collect = AskRound(2, SETTINGS, clock=clock), Collect(2, SETTINGS, clock=clock)
    run_ticks(round_, collect, clock, 60, 0.5)
    healthy = round_.tick_wall_s
    for _ in range(20):  # every round loses an answer and waits for its repeat
        round_.start(np.arange(2))
        round_.take(np.array([0]))
        while round_.due() is None:
            clock.now += 0.05
        round_.take(np.array([1]))
        round_.close()
    assert round_.tick_wall_s == healthy


def test_a_batch_of_inputs_counts_as_each_of_them_and_starts_the_hold_up_clock():
    """A shard's signals handed over in the process come as one batch."""
    clock = Clock()
    collect = Collect(3, SETTINGS, clock=clock)
    collect.add_all(np.array([0, 2]))
    assert collect.has.tolist() == [True, False, True]
    assert not collect.add(2) and collect.add(1)
    clock.now += SETTINGS.hold_up_s * 1.01
    assert collect.late()  # timed from the batch, not from the later add
    collect.reset()
    collect.add_all(np.array([], dtype=int))
    assert not collect.late()
