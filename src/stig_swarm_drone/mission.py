"""The firefighting behaviour of drones (paper section 3): modes, attractors,
water and battery. Pure numpy; no rclpy.

Like DroneGroup, whose control step it reuses, MissionDrones holds one drone
(in a drone node) or the whole swarm (in the in-process engine): every rule
is elementwise float64 arithmetic on per-drone rows, so a drone computes the
same bits either way. A drone uses only its own state, its own stencil
samples, the temperature under it, the swarm's shared best, the mission
phase and the landing command addressed to it; never another drone's position.

One tick of a drone: `step` (move toward the current attractor; the battery
drains with the distance flown), then `sense` (the temperature where it now
is updates its own best experience), then `decide` (mode switches and their
attractors, water drops). The phase, the landing commands and the swarm best
that `decide` takes are those of the previous tick's reports, as they would
reach a drone over the network.
"""

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from stig_swarm_drone.controller import ControllerGains, within
from stig_swarm_drone.drones import DroneGroup


class Phase(IntEnum):
    """Mission phases (paper section 3), set by the supervisor."""
    INITIALISATION = 0
    FIREFIGHTING = 1
    CHECK = 2
    LANDING = 3
    LANDED = 4


class Mode(IntEnum):
    """What a drone is doing; the per-drone modes coexist with the phases."""
    DOCKED = 0  # on the ground at its docking slot before take-off
    SEARCH = 1  # firefighting: searching for fire, pouring water
    WATER = 2  # flying to its reservoir slot to refill
    RECHARGING = 3  # flying to its docking slot, then charging on the ground there
    HOVERING = 4  # waiting at its point of the waiting area for its turn to land
    LANDING = 5  # flying to its docking slot to land
    LANDED = 6  # on the ground at its docking slot after the mission


@dataclass(frozen=True)
class MissionRules:
    """The drones' mission parameters (config section `mission`; units there)."""
    water_capacity_kg: float
    pour_kg: float
    pour_radius_m: float
    refill_below: float  # fraction of the capacity
    fire_k: float
    forget_drop_k: float
    battery_range_m: float
    recharge_below: float  # fraction of the range
    recharge_s: float
    period_s: float  # 1 / f


@dataclass(frozen=True)
class Patrol:
    """Where drones search when they have no fire to fight: an even spread
    pattern over the domain that each drone walks through, point by point."""
    seed: int
    swarm_size: int  # N: drone i's k-th point is point i + k N of the pattern
    domain_size: float  # m
    margin: float  # m, distance of the points from the domain edge


# The R2 low-discrepancy sequence (Roberts 2018): consecutive indices fill
# the unit square evenly, so the swarm's points spread over the whole domain.
_PLASTIC = 1.324717957244746
_R2_STEP = np.array([1.0 / _PLASTIC, 1.0 / _PLASTIC ** 2])


def spread_points(indices, seed: int, size: float, margin: float) -> np.ndarray:
    """Points (n, 2) of an even pattern over a square of side `size` less the
    margin, for integer `indices`; the seed shifts the whole pattern."""
    offset = np.random.default_rng(seed).random(2)
    indices = np.asarray(indices, dtype=np.float64)
    return margin + (size - 2.0 * margin) * np.mod(offset + (indices[:, None] + 1.0) * _R2_STEP, 1.0)


@dataclass(frozen=True)
class DroneReports:
    """What drones tell the supervisor, one row per drone: their state after
    a tick's decision, and their running totals."""
    mode: np.ndarray  # Mode values
    airborne: np.ndarray
    battery: np.ndarray  # fraction of a full charge
    water_kg: np.ndarray
    position: np.ndarray  # (n, 2) m, the drone's own
    best_position: np.ndarray  # (n, 2) m, of its own best experience
    best_temperature: np.ndarray  # K, of its own best experience
    sees_fire: np.ndarray  # the temperature under it is at least fire_k
    distance_m: np.ndarray  # flown so far
    water_drops: np.ndarray  # drops poured so far
    refills: np.ndarray
    recharges: np.ndarray


# The swarm best before any drone has read a temperature: colder than fire,
# so no drone is drawn to its (unused) position.
NO_SWARM_BEST = (np.zeros(2), 0.0)


class MissionDrones(DroneGroup):
    """Drones on the firefighting mission. `goal` is the current attractor;
    `arrival_tolerance` is how close to a slot counts as there (refill,
    charge, land). Drones start docked: on the ground, empty, fully charged.

    Per-drone places, (n, 2) m: `dock` (docking and charging slot), `reservoir`
    (water slot), `waiting` (hover point) and `recruit_offset` (the drone's
    place around the swarm best when it joins a fire found by another).
    """

    def __init__(self, ids, dock, reservoir, waiting, recruit_offset, patrol: Patrol, rules: MissionRules,
                 gains: ControllerGains, max_step: float, slot_tolerance: float, u: float,
                 stochastic_seed: int | None, steer=None):
        super().__init__(ids, dock, dock, gains, max_step, slot_tolerance, u, stochastic_seed, steer)
        self.rules = rules
        self.dock, self.reservoir, self.waiting = (np.array(p, dtype=np.float64).reshape(-1, 2)
                                                   for p in (dock, reservoir, waiting))
        self.recruit_offset = np.array(recruit_offset, dtype=np.float64).reshape(-1, 2)
        self.patrol = patrol
        n = len(self.ids)
        self.airborne[:] = False
        self.mode = np.full(n, Mode.DOCKED, dtype=np.int64)
        self.water_kg = np.zeros(n)
        self.battery_m = np.full(n, rules.battery_range_m)
        self.charge_left_s = np.zeros(n)
        self.patrol_round = np.zeros(n, dtype=np.int64)  # patrol points it has been over
        # Nothing sampled yet: a best of 0 K is colder than any reading.
        self.best_position = self.position.copy()
        self.best_temperature = np.zeros(n)
        self.temperature = np.zeros(n)  # K, the last reading under the drone
        self.distance_m = np.zeros(n)
        self.water_drops = np.zeros(n, dtype=np.int64)
        self.refills = np.zeros(n, dtype=np.int64)
        self.recharges = np.zeros(n, dtype=np.int64)

    def step(self, samples: np.ndarray, rows: np.ndarray | None = None) -> None:
        """Moves the flying drones `rows` toward their attractors; the
        battery drains by the distance flown."""
        every = slice(None) if rows is None else rows
        before = self.position[every].copy()
        gap = self.move(samples, rows) - before
        flown = np.sqrt(gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1])
        self.battery_m[every] -= flown
        self.distance_m[every] += flown

    def sense(self, temperature: np.ndarray) -> None:
        """The temperature (K) under each drone updates its best experience:
        a hotter reading becomes the best; a reading well below the best, at
        the best point (within the pour radius: as close as the drone gets in
        a crowd), means that fire was put out or burnt out, so the best is
        forgotten (reset to the reading); so is a best that is no longer fire."""
        r = self.rules
        temperature = np.asarray(temperature, dtype=np.float64)
        stale = within(self.position, self.best_position, r.pour_radius_m) & (
            (temperature < self.best_temperature - r.forget_drop_k)
            | ((temperature < r.fire_k) & (self.best_temperature >= r.fire_k)))
        renew = (temperature > self.best_temperature) | stale
        self.best_position[renew] = self.position[renew]
        self.best_temperature[renew] = temperature[renew]
        self.temperature = temperature

    def decide(self, phase: Phase, land: np.ndarray, swarm_best_position, swarm_best_temperature: float):
        """Mode switches, attractors and water drops for the next tick.

        `land`: the supervisor's landing command to each drone. Returns the
        drops poured now, (k, 3): x, y (m) and mass (kg).
        """
        r = self.rules
        mode = self.mode
        fighting = phase in (Phase.FIREFIGHTING, Phase.CHECK)
        land = np.asarray(land, dtype=bool)
        at_dock = within(self.position, self.dock, self.arrival_tolerance)

        # Arrivals: refill at the reservoir slot (instantly), touch down on the
        # docking slot to charge or to stay, finish charging.
        refill = (mode == Mode.WATER) & within(self.position, self.reservoir, self.arrival_tolerance)
        self.water_kg[refill] = r.water_capacity_kg
        self.refills += refill
        charging = (mode == Mode.RECHARGING) & ~self.airborne
        self.charge_left_s[charging] -= r.period_s
        charged = charging & (self.charge_left_s < 0.5 * r.period_s)  # half a tick: immune to rounding
        self.battery_m[charged] = r.battery_range_m
        self.recharges += charged
        touch_down = self.airborne & at_dock & ((mode == Mode.RECHARGING) | (mode == Mode.LANDING))
        self.charge_left_s[touch_down & (mode == Mode.RECHARGING)] = r.recharge_s

        # The mode a drone free to fly wants in this phase.
        wanted = np.where(self.battery_m < r.recharge_below * r.battery_range_m, Mode.RECHARGING,
                          np.where(land, Mode.LANDING, Mode.HOVERING) if phase == Phase.LANDING else
                          np.where(self.water_kg < r.refill_below * r.water_capacity_kg, Mode.WATER, Mode.SEARCH))
        on_ground = ~self.airborne | touch_down
        takes_off = (((mode == Mode.DOCKED) | (mode == Mode.LANDED)) & fighting) | (
            charged & (fighting | ((phase == Phase.LANDING) & ~land)))
        new_mode = np.where(touch_down, np.where(mode == Mode.LANDING, Mode.LANDED, mode), mode)
        new_mode = np.where(charged & (phase == Phase.LANDING) & land, Mode.LANDED, new_mode)
        free = takes_off | (self.airborne & ~touch_down & (phase != Phase.INITIALISATION) & (phase != Phase.LANDED))
        new_mode = np.where(free, wanted, new_mode)

        airborne = (self.airborne & ~touch_down) | takes_off
        # A drone that touches down or takes off starts still.
        still = on_ground | takes_off
        self.previous[still] = self.position[still]
        self.airborne = airborne
        self.mode = new_mode
        self.patrol_round += (new_mode == Mode.SEARCH) & within(self.position, self.patrol_point(), r.pour_radius_m)
        self.goal = self._attractor(swarm_best_position, swarm_best_temperature)

        pour = ((new_mode == Mode.SEARCH) & airborne & within(self.position, self.goal, r.pour_radius_m)
                & (self.temperature >= r.fire_k) & (self.water_kg >= r.pour_kg))
        self.water_kg[pour] -= r.pour_kg
        self.water_drops += pour
        return np.column_stack([self.position[pour], np.full(np.count_nonzero(pour), r.pour_kg)])

    def patrol_point(self) -> np.ndarray:
        """Each drone's current point of the patrol pattern."""
        p = self.patrol
        return spread_points(self.ids + self.patrol_round * p.swarm_size, p.seed, p.domain_size, p.margin)

    def _attractor(self, swarm_best_position, swarm_best_temperature: float) -> np.ndarray:
        """Each mode's attractor. Search: a drone whose own best is fire
        flies to it, the fire it found. One without fire of its own patrols:
        it flies from point to point of its patrol, so the swarm keeps
        sweeping the whole domain; once it has been over its first point, it
        joins the hottest fire known instead, at its place around the swarm
        best (spread, so the recruits cover the fire instead of piling onto
        one point). (Paper eq. 1's attractor with U = 0.5, the midpoint of
        the two bests, would park a drone that found a second fire halfway
        between the two, where there is nothing to put out.)"""
        own_fire = (self.best_temperature >= self.rules.fire_k)[:, None]
        elsewhere = self.patrol_point()
        if swarm_best_temperature >= self.rules.fire_k:
            join = np.asarray(swarm_best_position, dtype=np.float64) + self.recruit_offset
            elsewhere = np.where((self.patrol_round > 0)[:, None], join, elsewhere)
        search = np.where(own_fire, self.best_position, elsewhere)
        mode = self.mode[:, None]
        return np.select(
            [mode == Mode.SEARCH, mode == Mode.WATER, mode == Mode.HOVERING],
            [search, self.reservoir, self.waiting],
            self.dock)  # recharging, landing, and on the ground

    def reports(self) -> DroneReports:
        return DroneReports(self.mode.copy(), self.airborne.copy(), self.battery_m / self.rules.battery_range_m,
                            self.water_kg.copy(), self.position.copy(), self.best_position.copy(),
                            self.best_temperature.copy(), self.temperature >= self.rules.fire_k,
                            self.distance_m.copy(), self.water_drops.copy(), self.refills.copy(),
                            self.recharges.copy())


def swarm_best(best_position: np.ndarray, best_temperature: np.ndarray) -> tuple[np.ndarray, float]:
    """The swarm's shared best: the hottest of the drones' own bests (the
    first in drone order on a tie)."""
    k = int(np.argmax(best_temperature))
    return best_position[k].copy(), float(best_temperature[k])
