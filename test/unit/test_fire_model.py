"""Physics tests of the ROS-free fire model."""

import dataclasses
import math

import numpy as np
import pytest

from stig_fire_sim.model import (
    WATER_BOILING_POINT_K,
    WATER_LATENT_HEAT_J_KG,
    WATER_SPECIFIC_HEAT_J_KG_K,
    FireModel,
    FireParameters,
)
from stig_interfaces_py.model.choices import WaterModel
from stig_interfaces_py.model.config import ScenarioError, load_config

# The shipped mission's fire: the model's default constants (defaults.yaml, section fire).
DEFAULT = FireParameters.from_config(load_config("firefighting"))
# The scheme's physics is tested on Mandel et al. (2008)'s constants, with this
# project's heat-capacity water rule, whose front crosses a test domain in minutes.
MANDEL = dataclasses.replace(
    DEFAULT, diffusivity_m2_s=0.2136, ignition_radius_m=2.5, water_model=WaterModel.HEAT_CAPACITY
)


def fire(**overrides) -> FireParameters:
    return dataclasses.replace(MANDEL, **overrides)


# Planar travelling-wave speed of Mandel's constants, measured once with
# the converged scheme (0.1 m cells, dt = 0.0117 s): 0.1647 m/s (0.25 m cells
# give 0.1645, the default 0.5 m cells 0.1634).
PLANAR_FRONT_SPEED_M_S = 0.1647
# ... and of the default constants (k = 0.01 m^2/s) on the default 0.5 m cells,
# measured once: the front of a slow litter fire.
DEFAULT_FRONT_SPEED_M_S = 0.0303


def strip(width_m=60.0, height_m=1.0, **overrides):
    """A narrow west-east strip ignited along its west edge: a planar front."""
    model = FireModel(
        fire(domain_width_m=width_m, domain_height_m=height_m, ignition_points_m=(), **overrides)
    )
    model.temperature[:, model.x_centres < 2.0] = 1000.0
    return model


def front_position(profile, coordinates, level):
    """Outermost crossing of `level` along a 1D profile, linearly interpolated."""
    i = np.nonzero(profile >= level)[0].max()
    return coordinates[i] + (profile[i] - level) / (profile[i] - profile[i + 1]) * (
        coordinates[1] - coordinates[0]
    )


def test_planar_front_moves_at_travelling_wave_speed():
    model = strip()
    level = model.params.ignition_temperature_k
    positions = []
    for t in (40.0, 120.0, 200.0):
        model.step(t - model.time)
        positions.append(front_position(model.temperature[0], model.x_centres, level))
    speeds = np.diff(positions) / 80.0
    assert speeds[1] == pytest.approx(speeds[0], rel=0.02)
    assert speeds == pytest.approx([PLANAR_FRONT_SPEED_M_S] * 2, rel=0.03)


def test_the_default_fire_front_moves_at_its_measured_speed():
    model = FireModel(
        dataclasses.replace(
            DEFAULT, domain_width_m=20.0, domain_height_m=1.0, ignition_points_m=()
        )
    )
    model.temperature[:, model.x_centres < 2.0] = 1000.0
    level = model.params.ignition_temperature_k
    positions = []
    for t in (100.0, 200.0, 300.0):
        model.step(t - model.time)
        positions.append(front_position(model.temperature[0], model.x_centres, level))
    assert np.diff(positions) / 100.0 == pytest.approx([DEFAULT_FRONT_SPEED_M_S] * 2, rel=0.03)


def test_lone_ignition_spreads_outward_at_curvature_corrected_speed():
    # A circular front of radius R moves at c - k / R (eikonal relation of
    # reaction-diffusion fronts), approaching the planar speed c as R grows.
    params = fire(ignition_points_m=((50.0, 50.0),))
    model = FireModel(params)
    level = params.ignition_temperature_k
    centre_row = centre_col = 100  # cell centred at (50.25, 50.25) m
    times = (120.0, 180.0, 240.0)
    radii = []
    for t in times:
        model.step(t - model.time)
        rays = [
            front_position(
                model.temperature[centre_row, centre_col:], model.x_centres[centre_col:], level
            ),
            front_position(
                model.temperature[centre_row, centre_col::-1],
                -model.x_centres[centre_col::-1],
                level,
            ),
            front_position(
                model.temperature[centre_row:, centre_col], model.y_centres[centre_row:], level
            ),
            front_position(
                model.temperature[centre_row::-1, centre_col],
                -model.y_centres[centre_row::-1],
                level,
            ),
        ]
        radii_along_rays = np.abs(np.array(rays) - np.array([50.0, -50.0, 50.0, -50.0]))
        assert np.ptp(radii_along_rays) < 0.5  # spreads outward in every direction alike
        radii.append(radii_along_rays.mean())
    speeds = np.diff(radii) / np.diff(times)
    assert radii[0] > 15.0 and np.all(speeds > 0.0)
    assert speeds[1] == pytest.approx(speeds[0], rel=0.10)
    mid_radii = (np.array(radii[1:]) + np.array(radii[:-1])) / 2.0
    predicted = PLANAR_FRONT_SPEED_M_S - params.diffusivity_m2_s / mid_radii
    assert speeds == pytest.approx(predicted, rel=0.07)


def test_fuel_is_only_consumed():
    model = FireModel(fire(wind_m_s=(0.3, -0.2)))
    previous = model.fuel.copy()
    for k in range(240):
        model.step(0.25)
        if k == 100:
            model.pour_water([70.0, 60.0], [70.0, 30.0], 5.0, 2.0, 300.0)
        assert np.all(model.fuel <= previous)
        previous = model.fuel.copy()
    assert np.all(model.fuel >= 0.0)
    assert model.fuel_left() < 1.0


def test_without_fuel_temperature_decays_to_ambient():
    model = FireModel(
        fire(domain_width_m=20.0, domain_height_m=20.0, ignition_points_m=((10.0, 10.0),))
    )
    model.fuel[:] = 0.0
    ambient = model.params.ambient_temperature_k
    excess_heat = (model.temperature - ambient).sum()
    duration = 1000.0
    substeps = math.ceil(duration / model.stable_dt)
    model.step(duration)
    # Diffusion conserves heat, so the total excess decays as exp(-h t); the
    # Euler scheme's discrete decay factor is (1 - h dt) per sub-step.
    h = model.params.cooling_rate_per_s
    remaining = (model.temperature - ambient).sum()
    assert remaining == pytest.approx(
        excess_heat * (1.0 - h * duration / substeps) ** substeps, rel=1e-9
    )
    assert remaining == pytest.approx(excess_heat * math.exp(-h * duration), rel=0.02)
    assert np.abs(model.temperature - ambient).max() < 0.05
    assert model.is_extinguished()


def test_diffusion_alone_conserves_heat():
    model = FireModel(fire(heat_release_k_s=0.0, cooling_rate_per_s=0.0))
    total = model.temperature.sum()
    hottest, coldest = model.temperature.max(), model.temperature.min()
    for _ in range(100):
        model.step(model.stable_dt)
    assert model.temperature.sum() == pytest.approx(total, rel=1e-13)
    # At the stability limit the scheme is monotone: no new extrema.
    assert model.temperature.max() <= hottest and model.temperature.min() >= coldest
    assert model.temperature.max() < hottest - 100.0  # heat did spread


def test_water_on_burning_cell_follows_mass_weighted_rule():
    params = fire()
    model = FireModel(params)
    model.step(60.0)
    x, y, cell_t = model.hottest()
    assert cell_t > params.ignition_temperature_k
    i, j = int(y / params.cell_size_m), int(x / params.cell_size_m)
    untouched = model.temperature.copy()
    mass_w, water_t = 0.4, 290.0
    model.pour_water(x, y, mass_w, 0.0, water_t)  # radius 0: the one cell containing (x, y)

    cell_mass = params.surface_areal_mass_kg_m2 * params.cell_size_m**2
    c_w, c_c = WATER_SPECIFIC_HEAT_J_KG_K, params.surface_specific_heat_j_kg_k
    expected = (mass_w * c_w * water_t + cell_mass * c_c * cell_t) / (
        mass_w * c_w + cell_mass * c_c
    )
    assert model.temperature[i, j] == pytest.approx(expected, rel=1e-12)
    assert model.temperature[i, j] < cell_t
    untouched[i, j] = model.temperature[i, j]
    assert np.array_equal(model.temperature, untouched)
    assert model.moisture[i, j] == pytest.approx(mass_w / params.cell_size_m**2)


def test_a_drop_sets_a_cell_to_the_mass_weighted_average_and_leaves_no_water():
    """The authors' rule (Innocente & Grasso 2018), the default."""
    params = DEFAULT
    model = FireModel(params)
    model.step(30.0)
    x, y, cell_t = model.hottest()
    i, j = int(y / params.cell_size_m), int(x / params.cell_size_m)
    untouched = model.temperature.copy()
    mass_w, water_t = 0.4, 290.0
    model.pour_water(x, y, mass_w, 0.0, water_t)
    cell_mass = params.surface_areal_mass_kg_m2 * params.cell_size_m**2
    expected = (mass_w * water_t + cell_mass * cell_t) / (mass_w + cell_mass)
    assert model.temperature[i, j] == pytest.approx(expected, rel=1e-12)
    untouched[i, j] = model.temperature[i, j]
    assert np.array_equal(model.temperature, untouched)
    assert not model.moisture.any()


def isolated_hot_field(temperature_k=1000.0, **overrides):
    """A 10 m domain at one temperature, with neither combustion, losses nor diffusion."""
    model = FireModel(
        fire(
            **{
                "domain_width_m": 10.0,
                "domain_height_m": 10.0,
                "ignition_points_m": (),
                "heat_release_k_s": 0.0,
                "cooling_rate_per_s": 0.0,
                "diffusivity_m2_s": 0.0,
                **overrides,
            }
        )
    )
    model.temperature[:] = temperature_k
    return model


def test_a_drop_and_its_evaporation_balance_the_energy():
    """Heat counted above boiling point (where the vapour leaves): the field's
    and the water's before a drop equal the field's after it, and later the
    field's plus the latent heat of the water that evaporated."""
    model = isolated_hot_field()
    boiling = WATER_BOILING_POINT_K
    mass, water_t = 1.0, 293.15
    before = model.heat_j(boiling) + mass * WATER_SPECIFIC_HEAT_J_KG_K * (water_t - boiling)
    model.pour_water(5.0, 5.0, mass, 0.5, water_t)
    assert model.heat_j(boiling) == pytest.approx(before, rel=1e-12)
    wet = model.moisture > 0
    mixed = model.temperature[wet].copy()
    model.step(1.0 / 30.0)
    evaporated = mass - model.moisture.sum() * model.cell_area_m2
    assert evaporated > 0
    assert model.heat_j(boiling) + evaporated * WATER_LATENT_HEAT_J_KG == pytest.approx(
        before, rel=1e-12
    )
    # All the heat above boiling point in each wet cell, its water's included, went into
    # evaporation.
    capacity = model.params.surface_areal_mass_kg_m2 * model.params.surface_specific_heat_j_kg_k
    expected = (
        capacity + WATER_SPECIFIC_HEAT_J_KG_K * mass / (wet.sum() * model.cell_area_m2)
    ) * (mixed - boiling)
    np.testing.assert_allclose(model.temperature[wet], boiling, rtol=1e-12)
    np.testing.assert_allclose(
        evaporated, (expected / WATER_LATENT_HEAT_J_KG).sum() * model.cell_area_m2, rtol=1e-12
    )


def test_a_wet_cell_cools_more_slowly_by_the_heat_its_water_holds():
    # The same loss to the atmosphere h (T - Ta) in both, below boiling point, for one Euler step.
    dry, wet = (isolated_hot_field(370.0, cooling_rate_per_s=1.0) for _ in range(2))
    wet.moisture[:] = 0.5  # kg/m^2
    dry.step(0.01, allow_substeps=False)
    wet.step(0.01, allow_substeps=False)
    capacity = dry.params.surface_areal_mass_kg_m2 * dry.params.surface_specific_heat_j_kg_k
    assert dry.temperature[0, 0] == pytest.approx(370.0 - 0.7, rel=1e-12)
    np.testing.assert_allclose(
        wet.temperature - 370.0,
        (dry.temperature - 370.0) * capacity / (capacity + 0.5 * WATER_SPECIFIC_HEAT_J_KG_K),
        rtol=1e-9,
    )


def test_array_of_drops_equals_drops_one_by_one():
    one_by_one, at_once = FireModel(fire()), FireModel(fire())
    for model in (one_by_one, at_once):
        model.step(60.0)
    xs, ys, masses = [70.0, 70.5, 30.0], [70.0, 70.0, 75.0], [2.0, 3.0, 1.0]
    for x, y, mass in zip(xs, ys, masses):
        one_by_one.pour_water(x, y, mass, 1.5, 295.0)
    at_once.pour_water(xs, ys, masses, 1.5, 295.0)
    np.testing.assert_allclose(at_once.temperature, one_by_one.temperature, rtol=1e-12)
    np.testing.assert_allclose(at_once.moisture, one_by_one.moisture, rtol=1e-12)


def test_line_of_water_ahead_of_front_stops_it():
    target_x = 30.0

    def arrival_time(model):
        while model.time < 300.0:
            model.step(0.25)
            if model.temperature_at(target_x, 0.5) >= model.params.ignition_temperature_k:
                return model.time
        return None

    assert arrival_time(strip(height_m=4.0)) == pytest.approx(
        (target_x - 2.0) / PLANAR_FRONT_SPEED_M_S, rel=0.05
    )

    wetted = strip(height_m=4.0)
    across = np.arange(0.5, 4.0, 1.0)
    wetted.pour_water(
        np.full(across.shape, 20.0), across, 5.0, 1.0, 300.0
    )  # 5 kg per metre of front
    assert arrival_time(wetted) is None
    assert wetted.is_extinguished()
    assert wetted.fuel[:, wetted.x_centres > 25.0].min() == 1.0


def test_wind_pushes_the_front_downwind():
    params = fire(ignition_points_m=((50.0, 50.0),), wind_m_s=(0.5, 0.0))
    model = FireModel(params)
    model.step(90.0)
    row = model.temperature[100]
    burning = model.x_centres[row >= params.ignition_temperature_k]
    downwind, upwind = burning.max() - 50.0, 50.0 - burning.min()
    assert downwind > upwind + 5.0


def test_same_steps_give_identical_fields():
    models = [FireModel(fire(wind_m_s=(0.2, 0.1))) for _ in range(2)]
    for model in models:
        for k in range(200):
            model.step(1.0 / 30.0 if k % 2 else 0.7)
            if k == 50:
                model.pour_water([65.0, 60.0], [70.0, 30.0], [3.0, 4.0], 1.0, 300.0)
    assert np.array_equal(models[0].temperature, models[1].temperature)
    assert np.array_equal(models[0].fuel, models[1].fuel)
    assert models[0].time == models[1].time


def whole_grid(model: FireModel) -> FireModel:
    """The model stepping every cell of its grid, as it did before it
    stepped only the part of it away from ambient."""
    model._calm_stays = False
    return model


def burn_and_drench(model: FireModel, ticks: int = 600) -> FireModel:
    """The mission's steps with drops of water around the hottest cell
    (colder than ambient, so they spread the part away from it)."""
    rng = np.random.default_rng(7)
    for k in range(ticks):
        model.step(1.0 / 30.0 if k % 50 else 4.0)
        if k % 7 == 3:
            x, y = model.hottest()[:2]
            size = model.params.domain_width_m
            model.pour_water(
                np.clip(x + rng.normal(0.0, 4.0, 3), 0.0, size),
                np.clip(y + rng.normal(0.0, 4.0, 3), 0.0, size),
                [2.0, 1.0, 3.0],
                1.5,
                290.0,
            )
    return model


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"wind_m_s": (0.3, -0.2)},
        {"water_model": WaterModel.MASS_AVERAGE, "wind_m_s": (0.0, 0.4)},
        {"domain_width_m": 200.0, "domain_height_m": 200.0},
    ],
)
def test_stepping_the_part_away_from_ambient_gives_the_whole_grid_bits(overrides):
    part, whole = (burn_and_drench(FireModel(fire(**overrides))) for _ in range(2))
    whole = burn_and_drench(whole_grid(FireModel(fire(**overrides))))
    for name in ("temperature", "fuel", "moisture"):
        assert np.array_equal(getattr(part, name), getattr(whole, name)), name
    assert np.any(part.temperature == part.params.ambient_temperature_k)  # a part was left out


def test_an_ambient_whose_calm_cells_may_drift_steps_the_whole_grid():
    # At 310.7 K the diffusion of a calm cell, -4 Ta + Ta + Ta + Ta + Ta,
    # sums to 1e-13, not zero: leaving calm cells out could change bits.
    assert FireModel(fire(ambient_temperature_k=310.7))._changing_window() == (
        slice(0, 200),
        slice(0, 200),
    )
    model = FireModel(
        fire(domain_width_m=20.0, domain_height_m=20.0, ignition_points_m=((10.0, 5.0),))
    )
    # The ignition's disc of 2.5 m (rows 5-14, columns 15-24 of 0.5 m cells), grown by 2.
    assert model._changing_window() == (slice(3, 17), slice(13, 27))
    model.temperature[:] = model.params.ambient_temperature_k
    assert model._changing_window() is None


def test_large_step_is_split_into_equal_substeps():
    coarse, fine = FireModel(fire()), FireModel(fire())
    substeps = math.ceil(1.0 / coarse.stable_dt)
    coarse.step(1.0)
    for _ in range(substeps):
        fine.step(1.0 / substeps)
    np.testing.assert_allclose(coarse.temperature, fine.temperature, rtol=1e-13)


def test_step_beyond_stability_limit_without_substeps_is_rejected():
    model = FireModel(fire())
    model.step(model.stable_dt, allow_substeps=False)
    with pytest.raises(ValueError, match="stability limit"):
        model.step(1.1 * model.stable_dt, allow_substeps=False)


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        ({"diffusivity_m2_s": -0.1}, "diffusivity_m2_s"),
        ({"cell_size_m": 0.0}, "cell_size_m"),
        ({"cell_size_m": 0.3}, "domain_width_m"),
        ({"ignition_points_m": ((50.0, 120.0),)}, "ignition_points_m"),
        ({"ignition_temperature_k": 290.0}, "ignition_temperature_k"),
        ({"heat_release_k_s": float("nan")}, "heat_release_k_s"),
    ],
)
def test_bad_parameters_are_rejected(overrides, named):
    with pytest.raises(ValueError, match=named):
        fire(**overrides)


def test_every_parameter_comes_from_the_scenario_and_the_model_checks_its_physics():
    config = load_config(
        "firefighting",
        {
            "fire": {
                "cell_size_m": 1.0,
                "wind_m_s": [1, 0],
                "ignition_points_m": [[10, 20], [30, 40]],
            }
        },
    )
    params = FireParameters.from_config(config)
    assert params.wind_m_s == (1.0, 0.0) and params.ignition_points_m == (
        (10.0, 20.0),
        (30.0, 40.0),
    )
    assert FireModel(params).temperature.shape == (100, 100)
    assert {f.name for f in dataclasses.fields(FireParameters)} == {
        "domain_width_m",
        "domain_height_m",
        *config["fire"],
    }
    with pytest.raises(ScenarioError, match="ignition_temperature_k"):
        FireParameters.from_config(
            load_config("firefighting", {"fire": {"ignition_temperature_k": 290.0}})
        )


def test_bad_water_drops_are_rejected():
    model = FireModel(fire())
    for args in ((150.0, 50.0, 1.0), (50.0, 50.0, -1.0), (float("nan"), 50.0, 1.0)):
        with pytest.raises(ValueError, match="pour_water"):
            model.pour_water(*args, 1.0, 300.0)


def test_sampling_and_summaries():
    params = fire()
    model = FireModel(params)
    # Cell (i, j) is centred at ((j + 0.5) dx, (i + 0.5) dx), row 0 south.
    assert (
        model.temperature_at(70.25, 70.25)
        == model.temperature[140, 140]
        == params.ignition_spot_temperature_k
    )
    midpoint = model.temperature_at([68.0], [70.25])[0]
    assert midpoint == pytest.approx(model.temperature[140, 135:137].mean())
    assert model.temperature_at(-1.0, 50.0) == params.ambient_temperature_k
    x, y, hottest_t = model.hottest()
    assert hottest_t == params.ignition_spot_temperature_k
    assert min(math.dist((x, y), p) for p in params.ignition_points_m) <= params.ignition_radius_m
    spot_area = model.burning_area() / len(params.ignition_points_m)
    assert spot_area == pytest.approx(math.pi * params.ignition_radius_m**2, rel=0.1)
    assert model.fuel_left() == 1.0 and not model.is_extinguished()
    assert dataclasses.replace(params, ignition_points_m=()) != params
