"""Run configuration: shipped defaults, scenario files, command-line overrides.

A configuration is a plain nested dict whose keys and value types are those
of scenarios/defaults.yaml; everything that loads one validates it here, so
bad input fails once, early, with a message that names the problem.
"""

import argparse
import copy
import sys
from pathlib import Path

import numpy as np
import yaml

from stig_fire_sim.model import FireParameters
from stig_swarm_drone.avoidance import METHODS
from stig_swarm_drone.mission import spread_points

SCENARIO_DIR = Path(__file__).parent / "scenarios"
DEFAULTS_FILE = SCENARIO_DIR / "defaults.yaml"
KINDS = ("crossing", "firefighting")

# Keys that must be strictly positive numbers.
POSITIVE = {
    "drones", "speed", "freq", "max_sim_time", "domain_size",
    "swarm.inertia", "swarm.k_sigma", "swarm.r_ref", "swarm.stencil_dx", "swarm.collision_distance",
    "swarm.altitude", "crossing.radius", "crossing.spacing", "crossing.arrival_tolerance",
    "mission.initialisation_s", "mission.water_capacity_kg", "mission.pour_kg", "mission.drop_radius_m",
    "mission.water_temperature_k", "mission.pour_radius_m", "mission.fire_k",
    "mission.forget_drop_k", "mission.battery_range_m", "mission.recharge_s", "mission.slot_spacing_m",
    "mission.slot_tolerance_m", "mission.waiting_spacing_m", "mission.recruit_spread_m", "mission.quiet_s", "mission.check_s", "mission.landed_s",
    "mission.landing_priority", "fire.ignition_radius_m",
    "orca.sensing_radius_m", "orca.time_horizon_s", "orca.max_neighbours", "orca.radius_m",
}
# Keys that must be fractions strictly between 0 and 1.
FRACTIONS = {"mission.refill_below", "mission.recharge_below"}
# Mission places: [x, y] in m, inside the domain.
POINTS = {"mission.dock_origin_m", "mission.reservoir_origin_m", "mission.waiting_origin_m"}


class ScenarioError(ValueError):
    """A configuration that cannot be run; the message names the problem."""


def shipped_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml") if p.stem != "defaults")


def _read_yaml(path: Path) -> dict:
    try:
        text = path.read_text()
    except OSError as err:
        raise ScenarioError(f"cannot read scenario file {path}: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ScenarioError(f"scenario file {path} is not valid YAML: {str(err).splitlines()[0]}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario file {path} must hold a mapping of parameters, not {type(data).__name__}")
    return data


def _merge(base: dict, override: dict, prefix: str = "") -> None:
    for key, value in override.items():
        name = f"{prefix}{key}"
        if key not in base:
            raise ScenarioError(f"unknown parameter '{name}'")
        if isinstance(base[key], dict):
            if not isinstance(value, dict):
                raise ScenarioError(f"parameter '{name}' must be a mapping")
            _merge(base[key], value, f"{name}.")
        else:
            base[key] = value


def _check_types(config: dict, defaults: dict, prefix: str = "") -> None:
    for key, default in defaults.items():
        name, value = f"{prefix}{key}", config[key]
        if isinstance(default, dict):
            _check_types(value, default, f"{name}.")
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise ScenarioError(f"parameter '{name}' must be true or false, not {value!r}")
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScenarioError(f"parameter '{name}' must be a whole number, not {value!r}")
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise ScenarioError(f"parameter '{name}' must be a finite number, not {value!r}")
            config[key] = float(value)
        elif not isinstance(value, type(default)):
            raise ScenarioError(f"parameter '{name}' must be a {type(default).__name__}, not {value!r}")


def _get(config: dict, dotted: str):
    for part in dotted.split("."):
        config = config[part]
    return config


def load_config(scenario: str = "crossing", overrides: dict | None = None) -> dict:
    """Defaults, then the scenario (a shipped name or a YAML file), then overrides."""
    config = _read_yaml(DEFAULTS_FILE)
    defaults = copy.deepcopy(config)
    path = Path(scenario)
    if scenario in shipped_scenarios():
        path = SCENARIO_DIR / f"{scenario}.yaml"
    elif path.suffix not in (".yaml", ".yml") and not path.exists():
        raise ScenarioError(f"unknown scenario '{scenario}' (shipped: {', '.join(shipped_scenarios())}; or a YAML file)")
    _merge(config, _read_yaml(path))
    _merge(config, {k: v for k, v in (overrides or {}).items() if v is not None})
    _check_types(config, defaults)
    validate(config)
    return config


def validate(config: dict) -> None:
    if config["scenario"] not in KINDS:
        raise ScenarioError(f"unknown scenario kind '{config['scenario']}' (known: {', '.join(KINDS)})")
    for name in sorted(POSITIVE):
        if _get(config, name) <= 0:
            raise ScenarioError(f"parameter '{name}' must be > 0, got {_get(config, name)}")
    if config["seed"] < 0:
        raise ScenarioError(f"parameter 'seed' must be >= 0, got {config['seed']}")
    swarm = config["swarm"]
    if not 0.0 < swarm["inertia"] < 1.0:
        raise ScenarioError(f"parameter 'swarm.inertia' must be in (0, 1), got {swarm['inertia']}")
    if not 0.0 <= swarm["k_ca"] < 1.0:
        raise ScenarioError(f"parameter 'swarm.k_ca' must be in [0, 1), got {swarm['k_ca']}")
    if not 0.0 <= swarm["u"] <= 1.0:
        raise ScenarioError(f"parameter 'swarm.u' must be in [0, 1], got {swarm['u']}")
    if swarm["avoidance"] not in METHODS:
        raise ScenarioError(f"parameter 'swarm.avoidance' must be one of {', '.join(METHODS)}, "
                            f"got {swarm['avoidance']!r}")
    if config["crossing"]["jitter"] < 0:
        raise ScenarioError(f"parameter 'crossing.jitter' must be >= 0, got {config['crossing']['jitter']}")
    _validate_mission(config)
    if config["scenario"] == "crossing":
        if config["crossing"]["radius"] > config["domain_size"] / 2:
            raise ScenarioError("parameter 'crossing.radius' must fit in the domain (at most domain_size / 2)")
        capacity = sum(c for _, c in crossing_rings(config["crossing"]["radius"], config["crossing"]["spacing"]))
        if config["drones"] > capacity:
            raise ScenarioError(
                f"{config['drones']} drones do not fit on crossing rings of radius {config['crossing']['radius']} m "
                f"at {config['crossing']['spacing']} m spacing (at most {capacity})")
    else:
        _validate_mission_layout(config)


def _point(config: dict, name: str) -> np.ndarray:
    """An [x, y] parameter (m) that must lie in the domain."""
    value = _get(config, name)
    size = config["domain_size"]
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value)):
        raise ScenarioError(f"parameter '{name}' must be a point [x, y] of two finite numbers, got {value!r}")
    if not all(0.0 <= v <= size for v in value):
        raise ScenarioError(f"parameter '{name}' {value} must lie in the domain [0, {size}] m")
    return np.array(value, dtype=np.float64)


def _validate_mission(config: dict) -> None:
    mission = config["mission"]
    for name in sorted(FRACTIONS):
        if not 0.0 < _get(config, name) < 1.0:
            raise ScenarioError(f"parameter '{name}' must be in (0, 1), got {_get(config, name)}")
    if mission["pour_kg"] > mission["water_capacity_kg"]:
        raise ScenarioError(f"parameter 'mission.pour_kg' must be at most mission.water_capacity_kg "
                            f"({mission['water_capacity_kg']} kg), got {mission['pour_kg']}")
    for name in sorted(POINTS):
        _point(config, name)
    points = config["fire"]["ignition_points_m"]
    if not isinstance(points, list):
        raise ScenarioError(f"parameter 'fire.ignition_points_m' must be a list of points [x, y], got {points!r}")
    for point in points:
        _point({"domain_size": config["domain_size"], "fire": {"ignition_points_m": point}}, "fire.ignition_points_m")
    if not 0.0 <= mission["exploration_margin_m"] < config["domain_size"] / 2:
        raise ScenarioError("parameter 'mission.exploration_margin_m' must be in [0, domain_size / 2), "
                            f"got {mission['exploration_margin_m']}")
    try:
        fire_parameters(config)
    except ValueError as err:
        raise ScenarioError(f"the fire model does not accept this configuration: {err}") from None


def _validate_mission_layout(config: dict) -> None:
    """The slot grids and the waiting area of N drones fit in the domain."""
    mission, size, side = config["mission"], config["domain_size"], grid_side(config["drones"])
    for name, spacing in (("dock_origin_m", mission["slot_spacing_m"]), ("reservoir_origin_m", mission["slot_spacing_m"]),
                          ("waiting_origin_m", mission["waiting_spacing_m"])):
        far = _point(config, f"mission.{name}") + (side - 1) * spacing
        if np.any(far > size):
            raise ScenarioError(f"parameter 'mission.{name}': a grid of {side} x {side} points {spacing} m apart "
                                f"for {config['drones']} drones does not fit in the domain from there")


def crossing_rings(radius: float, spacing: float) -> list[tuple[float, int]]:
    """Concentric start rings, outermost first: (radius, how many drones fit)."""
    rings = []
    r = radius
    while r >= spacing:
        rings.append((r, int(2 * np.pi * r // spacing)))
        r -= spacing
    return rings


def initial_layout(config: dict) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal positions (N, 2) of every drone; deterministic in the seed.

    Crossing: drones fill the outer rings first, evenly spaced on each; a
    drone's goal is the point opposite its start through the centre.
    Firefighting: every drone starts docked in its slot, and returns there.
    """
    if config["scenario"] == "firefighting":
        dock = mission_places(config)["dock"]
        return dock, dock.copy()
    n = config["drones"]
    crossing = config["crossing"]
    offsets = []
    for r, capacity in crossing_rings(crossing["radius"], crossing["spacing"]):
        count = min(capacity, n - len(offsets))
        angles = 2 * np.pi * np.arange(count) / count
        offsets.extend(np.column_stack([r * np.cos(angles), r * np.sin(angles)]))
        if len(offsets) == n:
            break
    offsets = np.array(offsets)
    centre = np.full(2, config["domain_size"] / 2)
    rng = np.random.default_rng(config["seed"])
    start = centre + offsets + rng.uniform(-crossing["jitter"], crossing["jitter"], (n, 2))
    goal = centre - offsets + rng.uniform(-crossing["jitter"], crossing["jitter"], (n, 2))
    return start, goal


def grid_side(drones: int) -> int:
    """Points a side of the square slot grids and waiting area."""
    return int(np.ceil(np.sqrt(drones)))


def grid_points(origin, spacing: float, drones: int) -> np.ndarray:
    """One point per drone (N, 2) on a square grid from its south-west point,
    row by row from the south, west to east."""
    side = grid_side(drones)
    k = np.arange(drones)
    return np.asarray(origin, dtype=np.float64) + spacing * np.column_stack([k % side, k // side]).astype(np.float64)


def mission_places(config: dict) -> dict[str, np.ndarray]:
    """Every drone's mission places (N, 2) m: docking slot, water slot, hover
    point, and the place around the swarm best it takes to join a fire (an
    even pattern over a square of side mission.recruit_spread_m)."""
    mission, n = config["mission"], config["drones"]
    spread = mission["recruit_spread_m"]
    return {
        "dock": grid_points(mission["dock_origin_m"], mission["slot_spacing_m"], n),
        "reservoir": grid_points(mission["reservoir_origin_m"], mission["slot_spacing_m"], n),
        "waiting": grid_points(mission["waiting_origin_m"], mission["waiting_spacing_m"], n),
        "recruit_offset": spread_points(np.arange(n), config["seed"], spread, 0.0) - 0.5 * spread,
    }


def fire_parameters(config: dict) -> FireParameters:
    """The fire model on the scenario's domain, with its ignitions."""
    fire = config["fire"]
    return FireParameters(domain_width_m=config["domain_size"], domain_height_m=config["domain_size"],
                          ignition_points_m=tuple(tuple(p) for p in fire["ignition_points_m"]),
                          ignition_radius_m=fire["ignition_radius_m"])


def max_step(config: dict) -> float:
    """Longest move of a drone in one control period, v / f (m)."""
    return config["speed"] / config["freq"]


def parse_child_args(module: str, description: str, argv=None, add_arguments=lambda parser: None):
    """The command line of a child process `python -m <module> --config
    RUN/scenario.yaml` (plus what `add_arguments` adds) and its configuration:
    (args, config), or None after printing `<module>: error: ...` on stderr."""
    parser = argparse.ArgumentParser(prog=f"python -m {module}", description=description)
    parser.add_argument("--config", required=True, help="resolved scenario YAML written by spawn_swarm.py")
    add_arguments(parser)
    args = parser.parse_args(argv)
    config = load_child_config(args.config, module)
    return None if config is None else (args, config)


def load_child_config(path: str, prog: str) -> dict | None:
    """A child process's configuration (the resolved scenario.yaml the spawner
    wrote), or None after printing `prog: error: ...` on stderr."""
    try:
        return load_config(path)
    except ScenarioError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return None


def save_config(config: dict, path: Path) -> None:
    path.write_text(yaml.safe_dump(config, sort_keys=False))
