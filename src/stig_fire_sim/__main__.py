"""The fire process: python -m stig_fire_sim --config RUN/scenario.yaml

Steps the fire in the mission's lockstep (see fire_node) until the mission
ends or SIGINT/SIGTERM arrives, then prints one JSON line {"result": ...}
on stdout: fire_extinguished and burning_area_m2, as the fire stood after the
mission's last water drops. Logs go to stderr.
"""

import sys

from stig_fire_sim.fire_node import FireNode
from stig_interfaces_py.process import emit, node_process
from stig_mission.scenario import parse_child_args


def main(argv=None) -> int:
    parsed = parse_child_args("stig_fire_sim", __doc__.splitlines()[0], argv)
    if parsed is None:
        return 2
    _, config = parsed
    with node_process() as process:
        node = process.add(FireNode(config))
        process.spin(until=lambda: node.done)
        emit("result", {**node.results, "tick": node.poured_tick, "interrupted": process.interrupted})
    return 0


if __name__ == "__main__":
    sys.exit(main())
