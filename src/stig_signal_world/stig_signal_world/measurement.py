"""What a drone's receiver reads of the field at its stencil: the paper's
exact samples by default, or a real radio's (the paper's future work).

The world computes every drone's reading and sends it only that. The field
is the paper's eq. 4, the drone's own emission included (`hears_itself`);
a receiver that filters out its own transmitter (hears_itself: false) reads
the others' only. A reading then goes through, in order:

- log-normal shadowing: the field in dB plus Gaussian noise of
  `shadowing_db` standard deviation, one draw per drone, tick and stencil
  point from a stream keyed by (seed, tick), so any engine, batching or
  host split draws the same;
- quantisation: the dB value rounded to a multiple of `quantisation_db`,
  as a receiver's RSSI register does;
- sensitivity: a reading below `sensitivity_db` (0 dB is the field of one
  emitter at r_ref) reads nothing, 0;
- delay: a drone gets the reading of `delay_ticks` ticks before, or its
  oldest reading while it has none that old.

At the defaults (no noise, no quantisation, a floor below any field, no
delay) a reading is the field, bit for bit. Pure numpy.
"""

from dataclasses import dataclass

import numpy as np

# Keys the noise streams apart from the drones' U streams, (seed, drone id).
_NOISE_STREAM = 0x5E5


@dataclass(frozen=True)
class Receiver:
    hears_itself: bool
    shadowing_db: float
    quantisation_db: float
    sensitivity_db: float
    delay_ticks: int
    seed: int

    @classmethod
    def from_config(cls, config: dict) -> "Receiver":
        signal = config["signal"]
        return cls(
            signal["hears_itself"],
            signal["shadowing_db"],
            signal["quantisation_db"],
            signal["sensitivity_db"],
            signal["delay_ticks"],
            config["seed"],
        )

    def read(self, field: np.ndarray, drones: np.ndarray, tick: int, swarm: int) -> np.ndarray:
        """Readings (k, *stencil) of the field (k, *stencil) at the stencils of
        drones `drones` (ids out of `swarm`) at tick `tick`; delay aside."""
        if self.shadowing_db == 0.0 and self.quantisation_db == 0.0:
            # No dB round trip: a field above the floor stays bit for bit.
            return np.where(field < 10.0 ** (self.sensitivity_db / 10.0), 0.0, field)
        with np.errstate(divide="ignore"):  # a field of 0 is -inf dB: below any floor
            level_db = 10.0 * np.log10(field)
        if self.shadowing_db > 0.0:
            noise = self.noise(tick, swarm, field.shape[1:])
            level_db = level_db + self.shadowing_db * noise[drones]
        if self.quantisation_db > 0.0:
            level_db = self.quantisation_db * np.round(level_db / self.quantisation_db)
        return np.where(level_db < self.sensitivity_db, 0.0, 10.0 ** (level_db / 10.0))

    def noise(self, tick: int, swarm: int, stencil: tuple[int, ...]) -> np.ndarray:
        """Standard normal draws (swarm, *stencil): every drone's for this tick."""
        return np.random.default_rng([self.seed, tick, _NOISE_STREAM]).standard_normal(
            (swarm, *stencil)
        )


class Delay:
    """Hands a flying drone the reading of `ticks` ticks before, or its
    oldest since it took off; a drone on the ground gets its reading now
    (it does not steer by it)."""

    def __init__(self, ticks: int, swarm: int):
        self.ticks = ticks
        self._swarm = swarm
        self._past: dict[int, np.ndarray] = {}  # tick -> flying drones' readings, NaN if none

    def __call__(
        self, readings: np.ndarray, drones: np.ndarray, flying: np.ndarray, tick: int
    ) -> np.ndarray:
        """readings (k, *stencil) of `drones` (k,) at `tick`; `flying` (k,) which are airborne."""
        if self.ticks == 0:
            return readings
        if tick not in self._past:
            self._past = {t: r for t, r in self._past.items() if t >= tick - self.ticks}
            self._past[tick] = np.full((self._swarm, *readings.shape[1:]), np.nan)
        self._past[tick][drones[flying]] = readings[flying]
        handed = readings.copy()
        waiting = flying.copy()  # rows still to be handed a past reading
        corner = (drones,) + (0,) * (readings.ndim - 1)  # a reading's first point
        for t in sorted(self._past):  # oldest first: tick - ticks, if kept
            found = waiting & ~np.isnan(self._past[t][corner])
            handed[found] = self._past[t][drones[found]]
            waiting &= ~found
        return handed
