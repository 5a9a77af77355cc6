"""Swept collision detection and event counting."""

import numpy as np
import pytest

from stig_interfaces_py.model.choices import CollisionCount
from stig_signal_world.collisions import (
    RECONTACT_STEPS,
    CollisionCounter,
    closest_approach_sq,
    contact_pairs,
)
from stig_signal_world.field import sample_stencil
from stig_signal_world.radio import RadioField
from stig_signal_world.world import SignalWorld

DISTANCE = 0.5
MAX_STEP = 2.0


def closest_sq_by_hand(a0, a1, b0, b1):
    """Minimum over s in [0, 1] of |(a0 - b0) + s ((a1 - b1) - (a0 - b0))|^2."""
    d0, rel = np.subtract(a0, b0), np.subtract(a1, b1) - np.subtract(a0, b0)
    if rel @ rel == 0:
        return float(d0 @ d0)
    s = min(1.0, max(0.0, -(d0 @ rel) / (rel @ rel)))
    closest = d0 + s * rel
    return float(closest @ closest)


def test_closest_approach_hand_computed():
    start = np.array([[0.0, 0.0], [4.0, 1.0], [0.0, 5.0], [10.0, 10.0]])
    end = np.array([[2.0, 0.0], [2.0, 1.0], [0.0, 7.0], [10.0, 10.0]])
    i, j = np.array([0, 0, 0, 2]), np.array([1, 2, 3, 3])
    got = closest_approach_sq(start, end, i, j)
    # 0 and 1: d0 = (-4, -1), d1 = (0, -1): relative motion along x ends at the closest point, 1.
    # 0 and 2: d0 = (0, -5), d1 = (2, -7): moving apart, closest at the start, 25.
    # 0 and 3: 3 at rest: d0 = (-10, -10), d1 = (-8, -10): closest at the end, 164.
    # 2 and 3: d0 = (-10, -5), d1 = (-10, -3): closest at the end, 109.
    np.testing.assert_allclose(got, [1.0, 25.0, 164.0, 109.0], rtol=1e-14)


def test_closest_approach_in_mid_step():
    # Head-on, offset by 0.3 m sideways: they pass at 0.3 m halfway through the step.
    start = np.array([[0.0, 0.0], [2.0, 0.3]])
    end = np.array([[2.0, 0.0], [0.0, 0.3]])
    assert closest_approach_sq(start, end, np.array([0]), np.array([1]))[0] == pytest.approx(
        0.09, rel=1e-12
    )


def test_closest_approach_of_a_pair_moving_together_is_their_distance():
    start = np.array([[1.0, 1.0], [1.0, 4.0]])
    assert closest_approach_sq(start, start + [0.3, -0.2], np.array([0]), np.array([1]))[
        0
    ] == pytest.approx(9.0)


@pytest.mark.parametrize("seed", range(3))
def test_closest_approach_random_against_hand_formula(seed):
    rng = np.random.default_rng(seed)
    start = rng.uniform(0, 5, (30, 2))
    end = start + rng.uniform(-2, 2, (30, 2))
    i, j = np.triu_indices(30, k=1)
    expected = [closest_sq_by_hand(start[a], end[a], start[b], end[b]) for a, b in zip(i, j)]
    np.testing.assert_allclose(
        closest_approach_sq(start, end, i, j), expected, rtol=1e-10, atol=1e-12
    )


def test_swap_through_each_other_in_one_step_is_a_collision():
    # 2 m apart before and after the step, but they cross at the midpoint.
    start = np.array([[0.0, 0.0], [2.0, 0.0]])
    end = start[::-1].copy()
    assert (
        np.linalg.norm(start[0] - start[1]) > DISTANCE
        and np.linalg.norm(end[0] - end[1]) > DISTANCE
    )
    counter = CollisionCounter(DISTANCE, MAX_STEP)
    assert counter.update(start, end, np.ones(2, dtype=bool)) == 1
    assert counter.count == 1
    np.testing.assert_array_equal(
        contact_pairs(start, end, np.ones(2, dtype=bool), DISTANCE, MAX_STEP), [1]
    )


def test_pair_codes_are_i_times_n_plus_j():
    start = np.array([[0.0, 0.0], [50.0, 50.0], [0.2, 0.0], [50.0, 50.3]])
    pairs = contact_pairs(start, start, np.ones(4, dtype=bool), DISTANCE, MAX_STEP)
    np.testing.assert_array_equal(pairs, [0 * 4 + 2, 1 * 4 + 3])


def test_a_pair_in_contact_for_many_steps_counts_once():
    counter = CollisionCounter(DISTANCE, MAX_STEP)
    active = np.ones(3, dtype=bool)
    position = np.array([[0.0, 0.0], [0.3, 0.0], [20.0, 20.0]])
    for _ in range(50):
        new = position + [0.1, 0.05]
        counter.update(position, new, active)
        position = new
    assert counter.count == 1


def test_counted_by_pair_ticks_a_contact_counts_every_step_it_lasts():
    counter = CollisionCounter(DISTANCE, MAX_STEP, CollisionCount.PAIR_TICKS)
    active = np.ones(3, dtype=bool)
    position = np.array([[0.0, 0.0], [0.3, 0.0], [20.0, 20.0]])
    new_per_step = []
    for _ in range(50):
        new = position + [0.1, 0.05]
        new_per_step.append(counter.update(position, new, active))
        position = new
    assert counter.count == 1 and counter.total == counter.contact_steps == 50
    assert new_per_step == [1] * 50


def test_separating_and_touching_again_counts_twice():
    counter = CollisionCounter(DISTANCE, MAX_STEP)
    active = np.ones(2, dtype=bool)
    gaps = [1.0, 0.4, 0.3, 0.4, 1.0, 1.5, 1.0, 0.45, 0.2, 0.45, 2.0]  # touch, apart, touch, apart
    positions = [np.array([[0.0, 0.0], [g, 0.0]]) for g in gaps]
    new = [counter.update(a, b, active) for a, b in zip(positions, positions[1:])]
    assert counter.count == 2
    assert new == [1, 0, 0, 0, 0, 0, 1, 0, 0, 0]


def test_touching_at_a_step_boundary_is_continuous_contact():
    # In contact at the end of one step is in contact at the start of the next: still one event.
    counter = CollisionCounter(DISTANCE, MAX_STEP)
    active = np.ones(2, dtype=bool)
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([[0.0, 0.0], [0.4, 0.0]])
    c = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert counter.update(a, b, active) == 1
    assert counter.update(b, c, active) == 0
    assert counter.update(c, c, active) == 0
    assert counter.update(c, b, active) == 1
    assert counter.count == 2


@pytest.mark.parametrize("inactive", [[0], [1], [0, 1]])
def test_inactive_drones_never_count(inactive):
    start = np.array([[0.0, 0.0], [0.1, 0.0], [30.0, 30.0]])
    end = np.array([[0.0, 0.0], [0.2, 0.0], [30.5, 30.0]])
    active = np.ones(3, dtype=bool)
    active[inactive] = False
    counter = CollisionCounter(DISTANCE, MAX_STEP)
    for _ in range(5):
        counter.update(start, end, active)
    assert counter.count == 0
    assert len(contact_pairs(start, end, active, DISTANCE, MAX_STEP)) == 0


def brute_force_pairs(start, end, active, distance):
    n = len(start)
    return [
        i * n + j
        for i in range(n)
        for j in range(i + 1, n)
        if active[i]
        and active[j]
        and closest_sq_by_hand(start[i], end[i], start[j], end[j]) < distance**2
    ]


@pytest.mark.parametrize("seed", range(20))
def test_pruning_by_max_step_never_drops_a_real_contact(seed):
    rng = np.random.default_rng(seed)
    n, max_step = 60, 1.5
    start = rng.uniform(0, 12, (n, 2))
    # Moves of every length up to max_step in every direction.
    angle, length = rng.uniform(0, 2 * np.pi, n), max_step * np.sqrt(rng.uniform(0, 1, n))
    length[:5] = max_step
    end = start + np.column_stack([length * np.cos(angle), length * np.sin(angle)])
    active = rng.random(n) < 0.9
    got = contact_pairs(start, end, active, DISTANCE, max_step)
    expected = brute_force_pairs(start, end, active, DISTANCE)
    assert len(expected) > 0  # the test would be empty otherwise
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("layout", ["scattered", "on a grid", "a strip", "one cell"])
def test_the_cell_grid_finds_every_near_pair_and_no_other(dims, layout):
    """Against every pair's distance: points at exactly the reach apart and
    on the cells' edges included."""
    rng = np.random.default_rng(dims)
    n, reach = 300, 1.0
    points = {
        "scattered": lambda: rng.uniform(-20.0, 20.0, (n, dims)),
        "on a grid": lambda: np.round(rng.uniform(0.0, 8.0, (n, dims)) * 2.0) / 2.0,
        "a strip": lambda: rng.uniform(0.0, 1.0, (n, dims)) * [1.0, 200.0, 1.0][:dims],
        "one cell": lambda: rng.uniform(0.0, 0.9, (n, dims)),
    }[layout]()
    active = np.ones(n, dtype=bool)
    got = contact_pairs(points, points, active, reach, 0.0)
    expected = brute_force_pairs(points, points, active, reach)
    assert len(expected) > 0
    np.testing.assert_array_equal(got, expected)


# ---- the world
# --------------------------------------------------------------------------------------------


def make_world(start):
    return SignalWorld(
        np.array(start, dtype=float),
        RadioField(0.1, 0.1, len(start)),
        collisions=CollisionCounter(DISTANCE, MAX_STEP),
    )


def test_world_counts_a_swap_and_ignores_landed_and_lost_drones():
    world = make_world(
        [[0.0, 0.0], [2.0, 0.0], [10.0, 0.0], [12.0, 0.0], [20.0, 0.0], [22.0, 0.0]]
    )
    airborne = np.ones(6, dtype=bool)
    world.lose([4])
    world.airborne[2] = False  # landed before this step
    swapped = world.position[[1, 0, 3, 2, 5, 4]]
    assert world.advance(swapped, airborne) == 1
    assert world.collisions.count == 1
    assert world.tick == 1


def test_world_samples_only_flying_drones():
    world = make_world([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    world.lose([2])
    world.advance(world.position, np.array([True, True, True]))
    flying = world.flying
    np.testing.assert_array_equal(flying, [0, 1])
    expected = sample_stencil(world.position[:2], world.position[:2], 0.1, 0.1)
    np.testing.assert_array_equal(world.samples(flying), expected)
    assert not world.finished
    world.advance(world.position, np.array([False, False, True]))
    assert world.finished


def test_world_digest_depends_on_the_trajectory():
    a, b, c = (make_world([[0.0, 0.0], [5.0, 5.0]]) for _ in range(3))
    for world, dx in ((a, 0.1), (b, 0.1), (c, 0.1 + 1e-15)):
        world.advance(world.position + dx, np.ones(2, dtype=bool))
    assert a.digest() == b.digest() != c.digest()


def test_contact_time_and_re_contacts_beside_the_onsets():
    counter = CollisionCounter(distance=0.5, max_step=1.0)
    apart, touching = np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([[0.0, 0.0], [0.3, 0.0]])
    active = np.ones(2, dtype=bool)
    for positions in (
        [touching] * 3 + [apart] * 2 + [touching] + [apart] * (RECONTACT_STEPS + 2) + [touching]
    ):
        counter.update(positions, positions, active)
    assert counter.count == 3  # three onsets of contact
    assert (
        counter.recontacts == 1
    )  # the second came 3 steps after the pair's last contact; the third 8 steps after
    assert counter.contact_steps == 5
