"""The fire process: python -m stig_fire_sim --config RUN/scenario.yaml
(installed as `stig-fire`; `ros2 run stig_fire_sim fire`)

Steps the fire in the mission's lockstep (see fire_node) until the mission
ends or SIGINT/SIGTERM arrives, then prints one JSON line {"result": ...}
on stdout: fire_extinguished and burning_area_m2, as the fire stood after the
mission's last water drops. Logs go to stderr.
"""

import sys

from stig_fire_sim.fire_node import FireNode
from stig_interfaces_py.runtime.process import declare_run_parameters, run_node_process


def run(process, args, config) -> dict:
    node = process.add(FireNode(config, signing=process.signing))
    declare_run_parameters(node, config, args.config)
    process.spin(until=lambda: node.done, between_spins=node.ready.poll)
    return {**node.results, "tick": node.poured_tick}


def main(argv=None) -> int:
    return run_node_process("stig_fire_sim", __doc__.splitlines()[0], run, argv)


if __name__ == "__main__":
    sys.exit(main())
