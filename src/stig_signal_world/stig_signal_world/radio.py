"""The radio field as the drones read it: eq. 4 summed over the emitters at
each drone's stencil, through its receiver, with its delay. The world and
every drone host's field shard compute it with this one function; any split
of a tick's drones into calls reads the same bits (the kernel computes each
drone's row alone, the noise is drawn for the whole swarm from a stream
keyed by the tick, the delay keeps each drone's own readings). Pure numpy."""

import numpy as np

from stig_signal_world.field import own_stencil, sample_stencil
from stig_signal_world.measurement import Delay, Receiver


class RadioField:
    def __init__(
        self,
        r_ref: float,
        stencil_dx: float,
        swarm: int,
        path_loss_exponent: float = 2.0,
        receiver: Receiver | None = None,
    ):
        """`swarm`: the number of drones (ids 0 .. swarm - 1). `receiver`:
        what a drone reads of the field (measurement.py); the field itself
        if None."""
        self.r_ref = r_ref
        self.stencil_dx = stencil_dx
        self.swarm = swarm
        self.path_loss_exponent = path_loss_exponent
        self.receiver = receiver
        self._delay = Delay(receiver.delay_ticks if receiver else 0, swarm)

    @classmethod
    def from_config(cls, config: dict) -> "RadioField":
        return cls(
            config["swarm"]["r_ref"],
            config["swarm"]["stencil_dx"],
            config["drones"],
            path_loss_exponent=config["signal"]["path_loss_exponent"],
            receiver=Receiver.from_config(config),
        )

    def read(
        self,
        tick: int,
        drones: np.ndarray,
        position: np.ndarray,
        flying: np.ndarray,
        emitters: np.ndarray,
    ) -> np.ndarray:
        """What drones `drones` (k,) at `position` (k, D), `flying` (k,) of
        them emitting, read (k, *stencil) at tick `tick` of the field of
        `emitters` (every flying drone's position, in drone order)."""
        field = sample_stencil(
            position, emitters, self.stencil_dx, self.r_ref, self.path_loss_exponent
        )
        if self.receiver is None:
            return field
        if not self.receiver.hears_itself:
            # Sums of positive terms round monotonically: the rest is never below 0.
            field[flying] -= own_stencil(
                position[flying], self.stencil_dx, self.r_ref, self.path_loss_exponent
            )
        readings = self.receiver.read(field, drones, tick, self.swarm)
        return self._delay(readings, drones, flying, tick)
