"""The fire process: python -m stig_fire_sim --config RUN/scenario.yaml
(installed as `stig-fire`; `ros2 run stig_fire_sim fire`)

Steps the fire in the mission's lockstep (see fire_node) until the mission
ends or SIGINT/SIGTERM arrives, then prints one JSON line {"result": ...}
on stdout: fire_extinguished and burning_area_m2, as the fire stood after the
mission's last water drops (interrupted: as it stands). Logs go to stderr.
"""

import sys

from stig_fire_sim.fire_node import FireNode
from stig_interfaces_py.runtime.process import (
    Part,
    declare_run_parameters,
    run_node_process,
    spin_parts,
)


def add_arguments(parser) -> None:
    """The fire takes no options of its own."""


def start(process, args, config) -> Part:
    """The fire node on `process`; its result once the mission's last drops are poured."""
    node = process.add(FireNode(config, signing=process.signing))
    declare_run_parameters(node, config, args.config)
    return Part(
        lambda _error: node.results(),
        done=lambda: node.done,
        poll=node.ready.poll,
    )


def run(process, args, config) -> dict:
    return spin_parts(process, [start(process, args, config)])


def main(argv=None) -> int:
    return run_node_process("stig_fire_sim", __doc__.splitlines()[0], run, argv, add_arguments)


if __name__ == "__main__":
    sys.exit(main())
