"""Physics-based 2D wildfire model (ROS-free numpy core).

A reaction-diffusion model after Mandel et al. (2008), "A wildland fire model
with data assimilation", Math. Comput. Simul. 79(3):584-606, in the spirit of
FireProM-F (Grasso & Innocente 2020): a temperature (enthalpy) balance and a
fuel mass balance on a regular grid, with an ignition-temperature cutoff of the
Arrhenius heat release, Newton losses to the atmosphere, optional wind
advection, and water drops that cool and wet cells. Equations, parameter
values with their sources, the scheme and its stability limit are in
the package's FIRE_MODEL.md (src/stig_fire_sim/FIRE_MODEL.md).

API
---
``FireParameters``
    Validated dataclass of every model constant (SI units, temperatures in K).
    ``FireParameters.from_config(config)`` builds one from a scenario's
    ``fire`` section on its domain.
``FireModel(params)``
    State arrays, all shaped ``(ny, nx)``, float64:

    - ``temperature``: K.
    - ``fuel``: fraction of the initial fuel mass left in the cell (1 = unburnt
      homogeneous vegetation, 0 = nothing left to burn).
    - ``moisture``: water lying on the cell, kg/m^2; it must evaporate before
      the cell can heat above boiling point again.

    ``time`` is the simulated time in s since ignition.  ``stable_dt`` is the
    largest forward-Euler step in s that the scheme accepts.
    ``step(dt)`` advances by ``dt`` seconds, splitting it into equal sub-steps
    no longer than ``stable_dt`` (``allow_substeps=False`` raises ValueError
    instead).
    ``pour_water(x, y, mass_kg, radius_m, water_temperature_k)`` drops water
    (scalars or arrays of drops).
    ``temperature_at(x, y)`` samples the field (bilinear between cell centres).
    ``burning_area()`` m^2, ``fuel_left()`` fraction of the domain's full fuel
    load, ``hottest()`` -> (x, y, T), ``is_extinguished()``, and all of them as
    ``status()``.

Grid orientation
----------------
Cell (i, j) has its centre at x = (j + 0.5) * cell_size_m,
y = (i + 0.5) * cell_size_m: column j runs west to east (x), row i runs south
to north (y), so row 0 is the southern edge y = 0.  Arrays are C-ordered, so
``temperature.tobytes()`` starts with the southern row.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from stig_interfaces_py.model.choices import WaterModel
from stig_interfaces_py.model.config import ScenarioError
from stig_interfaces_py.model.places import FieldGrid

WATER_SPECIFIC_HEAT_J_KG_K = 4186.0
WATER_LATENT_HEAT_J_KG = 2.257e6
WATER_BOILING_POINT_K = 373.15


@dataclass(frozen=True)
class FireParameters:
    """Constants of the fire model (config section `fire`, with their
    sources there and in FIRE_MODEL.md), on a domain of width x height."""

    domain_width_m: float
    domain_height_m: float
    cell_size_m: float
    ambient_temperature_k: float
    diffusivity_m2_s: float  # k
    heat_release_k_s: float  # A: heating rate of unburnt fuel at r(T) = 1
    activation_temperature_k: float  # B
    cooling_rate_per_s: float  # h = A C0
    fuel_burn_rate_per_s: float  # C_S
    ignition_temperature_k: float
    burnout_fuel_fraction: float
    wind_m_s: tuple[float, float]
    ignition_points_m: tuple[tuple[float, float], ...]
    ignition_radius_m: float
    ignition_spot_temperature_k: float
    surface_areal_mass_kg_m2: float
    surface_specific_heat_j_kg_k: float
    water_model: WaterModel = WaterModel.MASS_AVERAGE

    @classmethod
    def from_config(cls, config: dict) -> FireParameters:
        """The scenario's fire on its domain; ScenarioError if the model rejects it."""
        fire = dict(
            config["fire"],
            wind_m_s=tuple(config["fire"]["wind_m_s"]),
            ignition_points_m=tuple(tuple(p) for p in config["fire"]["ignition_points_m"]),
            water_model=WaterModel.of(config),
        )
        try:
            return cls(
                domain_width_m=config["domain_size"], domain_height_m=config["domain_size"], **fire
            )
        except ValueError as err:
            raise ScenarioError(
                f"the fire model does not accept this configuration: {err}"
            ) from None

    @property
    def grid(self) -> FieldGrid:
        return FieldGrid(
            self.cell_size_m, self.domain_width_m, self.domain_height_m, self.ambient_temperature_k
        )

    def __post_init__(self) -> None:
        object.__setattr__(self, "water_model", WaterModel(self.water_model))
        self._check_numbers()
        self._check_relations()
        self._take_wind_and_ignitions()

    def _check_numbers(self) -> None:
        """Every scalar is a finite number (kept as a float), positive or
        non-negative as its meaning asks."""
        scalar_names = [
            f.name
            for f in dataclasses.fields(self)
            if f.name not in ("wind_m_s", "ignition_points_m", "water_model")
        ]
        for name in scalar_names:
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
            ):
                raise ValueError(f"fire parameter {name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in (
            "domain_width_m",
            "domain_height_m",
            "cell_size_m",
            "ambient_temperature_k",
            "surface_areal_mass_kg_m2",
            "surface_specific_heat_j_kg_k",
        ):
            if getattr(self, name) <= 0.0:
                raise ValueError(
                    f"fire parameter {name} must be positive, got {getattr(self, name)}"
                )
        for name in (
            "diffusivity_m2_s",
            "heat_release_k_s",
            "activation_temperature_k",
            "cooling_rate_per_s",
            "fuel_burn_rate_per_s",
            "ignition_radius_m",
        ):
            if getattr(self, name) < 0.0:
                raise ValueError(
                    f"fire parameter {name} must be non-negative, got {getattr(self, name)}"
                )

    def _check_relations(self) -> None:
        """The domain is whole cells; ignition is hotter than ambient and the
        spot at least that; the burnt-out fraction is below 1."""
        for name in ("domain_width_m", "domain_height_m"):
            cells = getattr(self, name) / self.cell_size_m
            if abs(cells - round(cells)) > 1e-9 * cells:
                raise ValueError(
                    f"fire parameter {name} ({getattr(self, name)}) must be a whole number "
                    f"of cells of cell_size_m ({self.cell_size_m})"
                )
        if self.ignition_temperature_k <= self.ambient_temperature_k:
            raise ValueError(
                "fire parameter ignition_temperature_k must exceed ambient_temperature_k, got "
                f"{self.ignition_temperature_k} <= {self.ambient_temperature_k}"
            )
        if self.ignition_spot_temperature_k < self.ignition_temperature_k:
            raise ValueError(
                "fire parameter ignition_spot_temperature_k must be at least "
                f"ignition_temperature_k, got {self.ignition_spot_temperature_k}"
            )
        if not 0.0 <= self.burnout_fuel_fraction < 1.0:
            raise ValueError(
                "fire parameter burnout_fuel_fraction must be in [0, 1), got "
                f"{self.burnout_fuel_fraction}"
            )

    def _take_wind_and_ignitions(self) -> None:
        """The wind as two finite floats, the ignitions as points in the domain."""
        wind = tuple(float(v) for v in self.wind_m_s)
        if len(wind) != 2 or not all(math.isfinite(v) for v in wind):
            raise ValueError(
                "fire parameter wind_m_s must be two finite numbers (vx, vy), got "
                f"{self.wind_m_s!r}"
            )
        object.__setattr__(self, "wind_m_s", wind)
        points = []
        for point in self.ignition_points_m:
            x, y = (float(v) for v in point)
            if not (0.0 <= x <= self.domain_width_m and 0.0 <= y <= self.domain_height_m):
                raise ValueError(
                    f"fire parameter ignition_points_m: point ({x}, {y}) is outside the domain "
                    f"[0, {self.domain_width_m}] x [0, {self.domain_height_m}] m"
                )
            points.append((x, y))
        object.__setattr__(self, "ignition_points_m", tuple(points))


class FireModel:
    """Temperature and fuel fields of the fire, advanced by explicit Euler steps."""

    def __init__(self, params: FireParameters) -> None:
        self.params = params
        p = self.params
        self.grid = p.grid
        self.ny, self.nx = self.grid.shape
        self.cell_area_m2 = p.cell_size_m**2
        self.x_centres = (np.arange(self.nx) + 0.5) * p.cell_size_m
        self.y_centres = (np.arange(self.ny) + 0.5) * p.cell_size_m

        self.temperature = np.full((self.ny, self.nx), p.ambient_temperature_k)
        self.fuel = np.ones((self.ny, self.nx))
        self.moisture = np.zeros((self.ny, self.nx))
        self._fuel_heat_capacity_j_m2_k = (
            p.surface_areal_mass_kg_m2 * p.surface_specific_heat_j_kg_k
        )
        self.time = 0.0
        self.stable_dt = self._stable_dt()
        # Scratch arrays reused by every Euler step (the first cells of each
        # for a window's step).
        self._tendency = np.empty(self.ny * self.nx)
        self._excess = np.empty(self.ny * self.nx)
        self._rate = np.empty(self.ny * self.nx)
        self._calm_stays = self._ambient_stays_ambient()
        if p.ignition_points_m:
            xs, ys = np.array(p.ignition_points_m).T
            cells = self._cells_within(xs, ys, np.full(xs.shape, p.ignition_radius_m))[0]
            self.temperature.flat[cells[cells >= 0]] = p.ignition_spot_temperature_k

    def _stable_dt(self) -> float:
        """Largest Euler step keeping the linear part monotone and the reaction resolved.

        dt <= 1 / (4k/dx^2 + (|vx|+|vy|)/dx + h + A max r'(T)) and dt <= 1 / C_S.
        """
        p = self.params
        u_ign = p.ignition_temperature_k - p.ambient_temperature_k
        b = p.activation_temperature_k
        # r(u) = exp(-B/u) is steepest at u = B/2; below ignition r is zero.
        u_steepest = max(b / 2.0, u_ign)
        max_rate_slope = b / u_steepest**2 * math.exp(-b / u_steepest) if b > 0 else 0.0
        rate = (
            4.0 * p.diffusivity_m2_s / p.cell_size_m**2
            + (abs(p.wind_m_s[0]) + abs(p.wind_m_s[1])) / p.cell_size_m
            + p.cooling_rate_per_s
            + p.heat_release_k_s * max_rate_slope
        )
        limits = [
            1.0 / rate if rate > 0 else math.inf,
            1.0 / p.fuel_burn_rate_per_s if p.fuel_burn_rate_per_s > 0 else math.inf,
        ]
        return min(limits)

    def step(self, dt: float, allow_substeps: bool = True) -> None:
        """Advance the fire by dt seconds (equal sub-steps of at most ``stable_dt``)."""
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f"dt must be a finite non-negative number of seconds, got {dt!r}")
        if dt == 0.0:
            return
        substeps = max(1, math.ceil(dt / self.stable_dt * (1.0 - 1e-12)))
        if substeps > 1 and not allow_substeps:
            raise ValueError(
                f"dt = {dt} s exceeds the stability limit {self.stable_dt:.6g} s of the explicit "
                "scheme; allow sub-stepping or use a smaller dt"
            )
        sub_dt = dt / substeps
        for _ in range(substeps):
            self._euler_step(sub_dt)
        self.time += dt

    def _ambient_stays_ambient(self) -> bool:
        """Whether a cell at ambient temperature whose four neighbours are at
        ambient too keeps exactly its temperature, fuel and water in a step:
        its diffusion sums m Ta for m = -4 .. 0, exact for some Ta and not
        for others, and it is below ignition and boiling point."""
        ambient = self.params.ambient_temperature_k
        calm = np.full((3, 3), ambient)
        return ambient < WATER_BOILING_POINT_K and not np.any(
            self._diffusion_and_advection(calm, np.empty_like(calm))
        )

    def _changing_window(self) -> tuple[slice, slice] | None:
        """The rows and columns of the cells an Euler step computes, or None
        if no cell can change: the box of every cell away from ambient
        temperature, grown by two cells. A cell next to the box can change,
        so it is computed with all its neighbours; the outer ring is ambient
        with ambient neighbours, so the box's zero-flux edge leaves it as the
        grid would. A fire of a few hectares on a large domain steps only
        its own part of it."""
        if not self._calm_stays:
            return slice(0, self.ny), slice(0, self.nx)
        away = self.temperature != self.params.ambient_temperature_k
        rows = np.flatnonzero(away.any(axis=1))
        if not len(rows):
            return None
        cols = np.flatnonzero(away.any(axis=0))
        return (
            slice(max(rows[0] - 2, 0), rows[-1] + 3),
            slice(max(cols[0] - 2, 0), cols[-1] + 3),
        )

    def _euler_step(self, dt: float) -> None:
        window = self._changing_window()
        if window is None:
            return
        # Contiguous copies, so that every ufunc runs the loops it runs on
        # the whole grid: the same bits in the window as over the grid.
        temperature, fuel, moisture = (
            np.ascontiguousarray(a[window]) for a in (self.temperature, self.fuel, self.moisture)
        )
        scratch = (
            a[: temperature.size].reshape(temperature.shape)
            for a in (self._tendency, self._excess, self._rate)
        )
        self._euler_step_on(dt, temperature, fuel, moisture, *scratch)
        if temperature.base is not self.temperature:  # a copy, not the grid itself
            self.temperature[window], self.fuel[window], self.moisture[window] = (
                temperature,
                fuel,
                moisture,
            )

    def _euler_step_on(self, dt, temperature, fuel, moisture, tendency, excess, rate) -> None:
        """One Euler step of the cells of `temperature`, `fuel` and
        `moisture` (updated in place), zero-flux at their edges."""
        p = self.params
        tendency = self._diffusion_and_advection(temperature, tendency)

        excess = np.subtract(temperature, p.ambient_temperature_k, out=excess)
        # Fuel-weighted Arrhenius rate S exp(-B / (T - Ta)), zero below the
        # ignition temperature (where the masked ufuncs leave the zeros alone).
        burning = temperature >= p.ignition_temperature_k
        rate.fill(0.0)
        np.divide(-p.activation_temperature_k, excess, out=rate, where=burning)
        np.exp(rate, out=rate, where=burning)
        rate *= fuel

        tendency += p.heat_release_k_s * rate
        tendency -= p.cooling_rate_per_s * excess
        # The tendency is a heat flux in units of the fuel layer's heat
        # capacity; water lying on a cell holds heat too, so it warms or
        # cools more slowly.
        wet = moisture > 0.0
        if wet.any():
            capacity = self._fuel_heat_capacity_j_m2_k
            tendency[wet] *= capacity / (capacity + WATER_SPECIFIC_HEAT_J_KG_K * moisture[wet])
        temperature += dt * tendency
        fuel -= (dt * p.fuel_burn_rate_per_s) * rate
        if wet.any():
            self._evaporate(temperature, moisture, wet)

    def _diffusion_and_advection(self, temperature: np.ndarray, out: np.ndarray) -> np.ndarray:
        """k lap(T) - v . grad(T) with zero-flux boundaries and upwind
        advection, written to `out`."""
        p = self.params
        t = temperature
        lap = np.multiply(t, -4.0, out=out)
        lap[:, 1:] += t[:, :-1]
        lap[:, :-1] += t[:, 1:]
        lap[1:, :] += t[:-1, :]
        lap[:-1, :] += t[1:, :]
        # Zero-flux boundary: the ghost cell beyond an edge equals the edge
        # cell, so diffusion conserves the total heat exactly.
        lap[:, 0] += t[:, 0]
        lap[:, -1] += t[:, -1]
        lap[0, :] += t[0, :]
        lap[-1, :] += t[-1, :]
        lap *= p.diffusivity_m2_s / p.cell_size_m**2

        # Upwind differences; the ghost cell makes the inflow edge gradient zero.
        vx, vy = p.wind_m_s
        if vx > 0.0:
            lap[:, 1:] -= (vx / p.cell_size_m) * (t[:, 1:] - t[:, :-1])
        elif vx < 0.0:
            lap[:, :-1] -= (vx / p.cell_size_m) * (t[:, 1:] - t[:, :-1])
        if vy > 0.0:
            lap[1:, :] -= (vy / p.cell_size_m) * (t[1:, :] - t[:-1, :])
        elif vy < 0.0:
            lap[:-1, :] -= (vy / p.cell_size_m) * (t[1:, :] - t[:-1, :])
        return lap

    def _evaporate(self, temperature, moisture, wet: np.ndarray) -> None:
        """Latent-heat sink: the heat a wet cell holds above boiling point (in
        its fuel layer and its water) evaporates water first; what is left
        heats the cell, and the water that remains, above boiling point."""
        water = moisture[wet]
        capacity = self._fuel_heat_capacity_j_m2_k + WATER_SPECIFIC_HEAT_J_KG_K * water
        surplus_j_m2 = capacity * np.maximum(temperature[wet] - WATER_BOILING_POINT_K, 0.0)
        evaporated = np.minimum(water, surplus_j_m2 / WATER_LATENT_HEAT_J_KG)
        boiling = evaporated > 0.0
        left = water - evaporated
        moisture[wet] = left
        cooled = WATER_BOILING_POINT_K + (surplus_j_m2 - evaporated * WATER_LATENT_HEAT_J_KG) / (
            self._fuel_heat_capacity_j_m2_k + WATER_SPECIFIC_HEAT_J_KG_K * left
        )
        temperature[wet] = np.where(boiling, cooled, temperature[wet])

    def heat_j(self, reference_k: float) -> float:
        """Sensible heat of the fuel layer and the water on it above reference_k (J)."""
        capacity = self._fuel_heat_capacity_j_m2_k + WATER_SPECIFIC_HEAT_J_KG_K * self.moisture
        return float(np.sum(capacity * (self.temperature - reference_k)) * self.cell_area_m2)

    def pour_water(self, x, y, mass_kg, radius_m, water_temperature_k) -> None:
        """Drop water on the cells whose centres lie within radius_m of (x, y).

        Arguments broadcast, so arrays give several drops at once.  Each drop's
        mass is shared equally among its cells (the cell containing the point if
        no centre is within the radius).  With the water model `mass_average`
        (Innocente & Grasso 2018) a cell's temperature becomes the mass-weighted
        average (m_w T_w + m_c T_c) / (m_w + m_c), m_c the surface layer's mass,
        and the water leaves.  With `heat_capacity` it becomes
        (m_w c_w T_w + m_c c_c T_c) / (m_w c_w + m_c c_c) and the water stays as
        moisture that must evaporate before the cell heats above boiling point;
        m_c c_c is the surface layer's plus that of water already on the cell.
        """
        x, y, mass, radius, water_t = np.broadcast_arrays(
            *(
                np.asarray(v, dtype=float).ravel()
                for v in (x, y, mass_kg, radius_m, water_temperature_k)
            )
        )
        p = self.params
        for name, values in (
            ("x", x),
            ("y", y),
            ("mass_kg", mass),
            ("radius_m", radius),
            ("water_temperature_k", water_t),
        ):
            if not np.all(np.isfinite(values)):
                raise ValueError(f"pour_water: {name} must be finite")
        if np.any(mass < 0.0) or np.any(radius < 0.0) or np.any(water_t <= 0.0):
            raise ValueError(
                "pour_water: mass_kg and radius_m must be non-negative and water_temperature_k "
                "positive"
            )
        if np.any((x < 0) | (x > p.domain_width_m) | (y < 0) | (y > p.domain_height_m)):
            raise ValueError(
                "pour_water: drop point outside the domain "
                f"[0, {p.domain_width_m}] x [0, {p.domain_height_m}] m"
            )

        cells, cell_counts = self._cells_within(x, y, radius)
        water_per_cell = np.repeat((mass / cell_counts)[:, None], cells.shape[1], axis=1)
        valid = cells >= 0
        flat_cells = cells[valid]
        water_mass = np.zeros(self.temperature.size)
        water_heat = np.zeros(self.temperature.size)
        np.add.at(water_mass, flat_cells, water_per_cell[valid])
        np.add.at(water_heat, flat_cells, (water_per_cell * water_t[:, None])[valid])

        touched = np.unique(flat_cells)
        mix = (
            self._mass_average
            if p.water_model is WaterModel.MASS_AVERAGE
            else self._heat_capacity_average
        )
        mix(touched, water_mass[touched], water_heat[touched])

    def _mass_average(self, cells, water_kg, water_kg_k) -> None:
        """The authors' rule: the mass-weighted average; the water leaves.
        water_kg_k: the sum of mass times temperature of the water on each cell."""
        cell_mass = self.cell_area_m2 * self.params.surface_areal_mass_kg_m2
        temperature = self.temperature.reshape(-1)
        temperature[cells] = (water_kg_k + cell_mass * temperature[cells]) / (water_kg + cell_mass)

    def _heat_capacity_average(self, cells, water_kg, water_kg_k) -> None:
        """Energy conserved: the heat-capacity-weighted average; the water stays.
        Water already lying on a cell is part of its heat capacity, so drops
        poured together or one by one give the same temperatures."""
        p = self.params
        moisture = self.moisture.reshape(-1)
        cell_heat_capacity = self.cell_area_m2 * (
            p.surface_areal_mass_kg_m2 * p.surface_specific_heat_j_kg_k
            + moisture[cells] * WATER_SPECIFIC_HEAT_J_KG_K
        )
        temperature = self.temperature.reshape(-1)
        temperature[cells] = (
            WATER_SPECIFIC_HEAT_J_KG_K * water_kg_k + cell_heat_capacity * temperature[cells]
        ) / (WATER_SPECIFIC_HEAT_J_KG_K * water_kg + cell_heat_capacity)
        moisture[cells] += water_kg / self.cell_area_m2

    def _cells_within(
        self, x: np.ndarray, y: np.ndarray, radius: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Flat indices (n_points, k; -1: none) of the cells centred within radius, and counts.

        A point whose disc holds no cell centre gets the cell that contains it.
        """
        size = self.params.cell_size_m
        reach = math.ceil(float(radius.max(initial=0.0)) / size) + 1
        offsets = np.arange(-reach, reach + 1)
        row_offsets, col_offsets = (
            a.ravel() for a in np.meshgrid(offsets, offsets, indexing="ij")
        )
        home_rows = np.clip(np.floor(y / size).astype(int), 0, self.ny - 1)
        home_cols = np.clip(np.floor(x / size).astype(int), 0, self.nx - 1)
        rows = home_rows[:, None] + row_offsets[None, :]
        cols = home_cols[:, None] + col_offsets[None, :]
        distance_sq = ((cols + 0.5) * size - x[:, None]) ** 2 + (
            (rows + 0.5) * size - y[:, None]
        ) ** 2
        inside = (
            (rows >= 0)
            & (rows < self.ny)
            & (cols >= 0)
            & (cols < self.nx)
            & (distance_sq <= radius[:, None] ** 2)
        )
        home = (row_offsets == 0) & (col_offsets == 0)
        inside[~inside.any(axis=1)] |= home
        cells = np.where(inside, rows * self.nx + cols, -1)
        return cells, inside.sum(axis=1)

    def temperature_at(self, x, y):
        """Temperature (K) at points, as a drone reads the field (FieldGrid.temperature_at)."""
        return self.grid.temperature_at(self.temperature, x, y)

    def _burning_cells(self) -> np.ndarray:
        p = self.params
        return (self.temperature >= p.ignition_temperature_k) & (
            self.fuel > p.burnout_fuel_fraction
        )

    def burning_area(self) -> float:
        """Area (m^2) of cells at or above ignition temperature that still have fuel."""
        return float(np.count_nonzero(self._burning_cells())) * self.cell_area_m2

    def fuel_left(self) -> float:
        """Fuel left as a fraction of the domain's full (unburnt) fuel load."""
        return float(self.fuel.mean())

    def hottest(self) -> tuple[float, float, float]:
        """(x, y, T) of the hottest cell centre (m, m, K)."""
        i, j = np.unravel_index(np.argmax(self.temperature), self.temperature.shape)
        return float(self.x_centres[j]), float(self.y_centres[i]), float(self.temperature[i, j])

    def is_extinguished(self) -> bool:
        """True when no cell is burning (hot cells without fuel may still re-ignite neighbours)."""
        return not self._burning_cells().any()

    def status(self) -> dict[str, float]:
        """What /fire/status reports: burning_area_m2, fuel_left, hottest_x,
        hottest_y, hottest_k, and extinguished (1.0 or 0.0)."""
        x, y, hottest_k = self.hottest()
        return {
            "burning_area_m2": self.burning_area(),
            "fuel_left": self.fuel_left(),
            "hottest_x": x,
            "hottest_y": y,
            "hottest_k": hottest_k,
            "extinguished": float(self.is_extinguished()),
        }


def fire_results(model: FireModel) -> dict:
    """The fire's entries in a mission's results.json."""
    return {"fire_extinguished": model.is_extinguished(), "burning_area_m2": model.burning_area()}
