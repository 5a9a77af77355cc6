"""Ground truth of the swarm as the world sees it: where every drone is, which
are airborne, which were lost, collisions and the trajectory digest. No drone
node is ever given it: each gets only its own stencil readings (the graph's
field shards compute them beside the drones from the world's broadcast).
Pure numpy."""

import hashlib

import numpy as np

from stig_interfaces_py.model.choices import ScenarioKind
from stig_interfaces_py.model.places import starts_and_goals
from stig_signal_world.collisions import CollisionCounter
from stig_signal_world.radio import RadioField


class SignalWorld:
    def __init__(
        self,
        start: np.ndarray,
        radio: RadioField,
        collisions: CollisionCounter,
        airborne: np.ndarray | None = None,
    ):
        """`airborne`: which drones start in the air (emitting, counted for
        collisions); all of them if None."""
        self.position = np.array(start, dtype=np.float64)
        n = len(self.position)
        self.airborne = (
            np.ones(n, dtype=bool) if airborne is None else np.array(airborne, dtype=bool)
        )
        self.lost = np.zeros(n, dtype=bool)
        self.radio = radio
        self.collisions = collisions
        self.tick = 0
        self._digest = hashlib.sha256()
        self._digest.update(self.position.tobytes())
        self.trajectory = [self.position]  # every drone's (x, y), or (x, y, z), at every tick

    @classmethod
    def from_config(cls, config: dict) -> "SignalWorld":
        """Crossing drones start in the air; firefighting drones start docked."""
        start, _ = starts_and_goals(config)
        return cls(
            start,
            RadioField.from_config(config),
            CollisionCounter.from_config(config),
            airborne=np.full(len(start), ScenarioKind.of(config) is ScenarioKind.CROSSING),
        )

    @property
    def flying(self) -> np.ndarray:
        """Indices of drones that emit and are steered: airborne and not lost."""
        return np.flatnonzero(self.airborne & ~self.lost)

    def samples(self, flying: np.ndarray) -> np.ndarray:
        """(len(flying), *stencil) stencil readings of the cumulative field."""
        return self.samples_at(flying, self.position[flying])

    def samples_at(self, drones: np.ndarray, emitters: np.ndarray) -> np.ndarray:
        """What drones `drones` read (len(drones), *stencil) at their stencils of
        the field of `emitters` (the flying drones' positions, in drone
        order). Any split of a tick's drones into calls reads the same."""
        flying = self.airborne[drones] & ~self.lost[drones]
        return self.radio.read(self.tick, drones, self.position[drones], flying, emitters)

    def advance(self, new_position: np.ndarray, airborne: np.ndarray) -> int:
        """Takes every drone's position after the step; returns new collisions."""
        return self.count_collisions(self.move(new_position, airborne))

    def move(self, new_position: np.ndarray, airborne: np.ndarray) -> tuple:
        """Takes every drone's position after the step, and returns the step
        for count_collisions, which may come later (the graph's world counts
        while the drones compute the next tick)."""
        start, active = self.position, self.airborne & ~self.lost
        self.position = np.array(new_position, dtype=np.float64)
        self.airborne = np.array(airborne, dtype=bool)
        self.tick += 1
        self._digest.update(self.position.tobytes())
        self.trajectory.append(self.position)
        return start, self.position, active

    def count_collisions(self, step: tuple) -> int:
        """Counts a step move returned; returns its new collisions."""
        return self.collisions.update(*step)

    def lose(self, ids) -> None:
        """Removes drones that stopped answering from the field and the collision count."""
        self.lost[ids] = True

    @property
    def finished(self) -> bool:
        return not np.any(self.airborne & ~self.lost)

    def digest(self) -> str:
        return self._digest.hexdigest()

    def summary(self, freq: float, wall_time_s: float, completed: bool) -> dict:
        """The run's figures in the results contract."""
        sim_time = self.tick / freq
        return {
            "collisions": self.collisions.total,
            "collision_onsets": self.collisions.count,
            "contact_time_s": self.collisions.contact_steps / freq,
            "recontacts": self.collisions.recontacts,
            "mission_duration_s": sim_time,
            "sim_time_s": sim_time,
            "ticks": self.tick,
            "wall_time_s": wall_time_s,
            "real_time_factor": sim_time / wall_time_s if wall_time_s > 0 else None,
            "landed": int(np.count_nonzero(~self.airborne & ~self.lost)),
            "lost_drones": np.flatnonzero(self.lost).tolist(),
            "trajectory_digest": self.digest(),
            "completed": completed,
        }
