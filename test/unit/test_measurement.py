"""What a drone reads of the field (signal:) and how it flies (dynamics:): the
paper's exact samples and kinematic steps by default, bit for bit; a real
radio's readings and a point mass's flight as options (issue 13)."""

import math

import numpy as np
import pytest

from stig_bringup.engine.inprocess import run_inprocess
from stig_interfaces_py.model.config import ScenarioError, load_config
from stig_signal_world.field import sample_stencil
from stig_signal_world.measurement import Delay, Receiver
from stig_signal_world.radio import RadioField
from stig_swarm_drone.avoidance import Rule, Stigmergy, steering
from stig_swarm_drone.dynamics import PointMass

R_REF = 0.1


def receiver(**settings):
    return Receiver(
        **{
            "hears_itself": True,
            "shadowing_db": 0.0,
            "quantisation_db": 0.0,
            "sensitivity_db": -200.0,
            "delay_ticks": 0,
            "seed": 4,
            **settings,
        }
    )


def some_field(drones=50, seed=0):
    positions = np.random.default_rng(seed).uniform(0.0, 30.0, (drones, 2))
    return positions, sample_stencil(positions, positions, 0.1, R_REF)


def test_the_default_receiver_reads_the_field_bit_for_bit():
    _, field = some_field()
    assert np.array_equal(receiver().read(field, np.arange(50), 7, 50), field)
    assert np.array_equal(Delay(0, 50)(field, np.arange(50), np.ones(50, bool), 7), field)


def test_at_the_defaults_the_crossing_is_every_earlier_versions_bit_for_bit():
    # pinned: the 100-drone crossing at v = 10, f = 30 of every earlier version. Its C
    # changed with the count fitted to Table 1 (pair-ticks at 0.6 m); the trajectory did
    # not (the onsets at 0.5 m it counted before: 114).
    results = run_inprocess(load_config("crossing", {"drones": 100}))
    assert (results["collisions"], results["collision_onsets"]) == (915, 310)
    assert results["trajectory_digest"] == (
        "7ee760c229d607e06e20251be4bc0c09270e5e9f2b9d7d1f8e85673d147eeee0"
    )


def test_shadowing_is_gaussian_in_db_with_the_standard_deviation_asked():
    _, field = some_field(400)
    read = receiver(shadowing_db=4.0).read(field, np.arange(400), 3, 400)
    error_db = 10 * np.log10(read / field)
    assert abs(error_db.mean()) < 0.1 and error_db.std() == pytest.approx(4.0, rel=0.03)


def test_the_noise_depends_on_seed_tick_drone_and_point_not_on_batching():
    _, field = some_field()
    r = receiver(shadowing_db=2.0)
    everyone = r.read(field, np.arange(50), 9, 50)
    # drones 10..19 in a call of their own, in another order: the same readings
    mine = np.arange(19, 9, -1)
    assert np.array_equal(r.read(field[mine], mine, 9, 50), everyone[mine])
    assert not np.array_equal(r.read(field, np.arange(50), 10, 50), everyone)  # another tick
    assert not np.array_equal(
        receiver(shadowing_db=2.0, seed=5).read(field, np.arange(50), 9, 50), everyone
    )
    assert len(np.unique(everyone / field)) == everyone.size  # every point its own draw


def test_quantised_readings_are_multiples_of_the_step_in_db():
    _, field = some_field()
    read = receiver(quantisation_db=0.5).read(field, np.arange(50), 0, 50)
    steps = 10 * np.log10(read) / 0.5
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert np.all(np.abs(10 * np.log10(read / field)) <= 0.25 + 1e-9)


def test_below_the_sensitivity_a_reading_is_nothing():
    field = np.array([[[1.0, 1e-3, 1e-5]] * 3])  # 0, -30, -50 dB
    for settings in ({}, {"quantisation_db": 0.1}):
        read = receiver(sensitivity_db=-40.0, **settings).read(field, np.array([0]), 0, 1)
        np.testing.assert_allclose(read[0, :, :2], field[0, :, :2], rtol=1e-6)
        assert np.all(read[0, :, 2] == 0.0)


def test_a_delayed_drone_steers_by_the_reading_of_ticks_before():
    delay = Delay(2, 3)
    flying = np.array([True, True, False])
    handed = [delay(np.full((3, 3, 3), float(t)), np.arange(3), flying, t) for t in range(5)]
    # drones 0 and 1: tick 0's reading at ticks 0, 1 and 2 (none older yet), then t - 2;
    # drone 2, on the ground, reads now
    assert [h[0, 0, 0] for h in handed] == [0.0, 0.0, 0.0, 1.0, 2.0]
    assert [h[2, 0, 0] for h in handed] == [0.0, 1.0, 2.0, 3.0, 4.0]
    # a drone that takes off at tick 5 gets its own oldest, not another drone's
    handed = delay(np.full((3, 3, 3), 5.0), np.arange(3), np.ones(3, bool), 5)
    assert handed[2, 0, 0] == 5.0 and handed[0, 0, 0] == 3.0


def test_a_delay_gives_the_same_readings_whatever_the_split_of_a_tick():
    one, split = Delay(3, 6), Delay(3, 6)
    rng = np.random.default_rng(2)
    for tick in range(8):
        readings = rng.uniform(size=(6, 3, 3))
        flying = np.ones(6, bool)
        whole = one(readings, np.arange(6), flying, tick)
        parts = [np.array([4, 1]), np.array([0, 5, 2, 3])]
        for part in parts:
            assert np.array_equal(split(readings[part], part, flying[part], tick), whole[part])


@pytest.mark.parametrize("dims", [2, 3])
def test_field_shards_each_with_its_own_radio_read_what_one_radio_reads_for_all(dims):
    """The graph's shards: each host's RadioField (its own delay) computes
    its drones only, from every emitter; noise, quantisation, a receiver that
    does not hear itself, a delay and drones on the ground, bit for bit."""
    settings = dict(shadowing_db=4.0, quantisation_db=0.5, hears_itself=False, delay_ticks=2)
    n, rng = 30, np.random.default_rng(5)

    def radio():
        return RadioField(R_REF, 0.1, n, path_loss_exponent=2.5, receiver=receiver(**settings))

    whole, shards = radio(), [radio() for _ in range(3)]
    parts = [np.arange(0, 7), np.arange(7, 20), np.arange(20, n)]
    for tick in range(6):
        position = rng.uniform(0.0, 20.0, (n, dims))
        flying = rng.uniform(size=n) < 0.8
        drones = np.arange(n)
        everyone = whole.read(tick, drones, position, flying, position[flying])
        for shard, part in zip(shards, parts, strict=True):
            read = shard.read(tick, part, position[part], flying[part], position[flying])
            assert np.array_equal(read, everyone[part]), tick


@pytest.mark.parametrize("exponent", [2.0, 3.0, 4.5])
def test_the_path_loss_exponent_sets_how_one_emitter_fades(exponent):
    samples = sample_stencil(np.array([[0.0, 0.0]]), np.array([[0.0, 2.0]]), 0.5, R_REF, exponent)
    # the stencil's centre is 2 m away, its north point 1.5 m
    assert samples[0, 1, 1] == pytest.approx((R_REF / 2.0) ** exponent, rel=1e-12)
    assert samples[0, 0, 1] == pytest.approx((R_REF / 1.5) ** exponent, rel=1e-12)


@pytest.mark.parametrize(
    "overrides, named",
    [
        ({"signal": {"shadowing_db": -1.0}}, "signal.shadowing_db"),
        ({"signal": {"delay_ticks": 1.5}}, "signal.delay_ticks"),
        ({"signal": {"path_loss_exponent": 0.0}}, "signal.path_loss_exponent"),
        ({"dynamics": {"model": "rocket"}}, "dynamics.model"),
        ({"dynamics": {"max_acceleration_m_s2": 0.0}}, "dynamics.max_acceleration_m_s2"),
    ],
)
def test_bad_signal_and_dynamics_settings_are_named(overrides, named):
    with pytest.raises(ScenarioError, match=named.replace(".", r"\.")):
        load_config("crossing", overrides)


# ---- dynamics -----------------------------------------------------------------------------


def crossing(**overrides):
    return load_config("crossing", {"drones": 30, "speed": 10.0, "freq": 30.0, **overrides})


def test_kinematic_flight_is_the_avoidance_method_itself():
    kinematic = steering(crossing())
    assert isinstance(kinematic, Rule) and isinstance(kinematic.rule, Stigmergy)
    assert isinstance(steering(crossing(dynamics={"model": "point_mass"})), PointMass)


def test_a_point_mass_at_rest_follows_its_command_as_a_first_order_system():
    period, tau = 1 / 30, 0.1
    fly = PointMass(lambda p, *_: p + [1 / 3, 0.0], period, tau, 1e9)
    position = previous = np.zeros((1, 2))
    speeds = []
    for _ in range(30):
        position, previous = fly(position, previous, None, None, None), position
        speeds.append((position - previous)[0, 0] / period)
    # v_k = v_cmd (1 - exp(-k T / tau)) for a held command of 10 m/s
    expected = 10.0 * (1 - np.exp(-np.arange(1, 31) * period / tau))
    np.testing.assert_allclose(speeds, expected, rtol=1e-9)


def flown_path(config, tmp_path) -> tuple[dict, np.ndarray]:
    path = tmp_path / f"{config['dynamics']['model']}.npy"
    results = run_inprocess(config, trajectory=path)
    return results, np.load(path)


def test_a_point_mass_never_accelerates_beyond_its_cap_nor_flies_beyond_v(tmp_path):
    config = crossing(dynamics={"model": "point_mass", "max_acceleration_m_s2": 8.0})
    results, trajectory = flown_path(config, tmp_path)
    assert results["completed"]
    velocity = np.diff(trajectory, axis=0) * config["freq"]
    acceleration = np.linalg.norm(np.diff(velocity, axis=0), axis=-1) * config["freq"]
    # a drone lands, and stops, within the arrival tolerance: as in the paper, at once
    flying = np.linalg.norm(velocity, axis=-1) > 0
    assert acceleration[flying[1:]].max() <= 8.0 * (1 + 1e-9)
    assert np.linalg.norm(velocity, axis=-1).max() <= 10.0 * (1 + 1e-9)
    _, kinematic = flown_path(crossing(), tmp_path)
    turns = np.linalg.norm(np.diff(kinematic, n=2, axis=0), axis=-1) * config["freq"] ** 2
    assert np.percentile(turns[turns > 0], 99) > 10 * 8.0  # the paper's drones turn at once


def test_a_point_mass_row_computes_to_the_same_bits_alone_or_in_a_batch():
    fly = steering(crossing(dynamics={"model": "point_mass"}))
    rng = np.random.default_rng(1)
    position = rng.uniform(0, 20, (12, 2))
    previous = position - rng.uniform(-0.3, 0.3, (12, 2))
    goal = rng.uniform(0, 20, (12, 2))
    samples = sample_stencil(position, position, 0.1, R_REF)
    batch = fly(position, previous, goal, samples, 1.0)
    for k in range(12):
        one = fly(
            position[k : k + 1], previous[k : k + 1], goal[k : k + 1], samples[k : k + 1], 1.0
        )
        assert np.array_equal(one[0], batch[k])
    assert math.isfinite(batch.sum())
