"""A drone host process: many drone nodes, one EventsExecutor.

    python -m stig_swarm_drone.host --config RUN/scenario.yaml --drones 0-24

Every drone is still its own node in the graph; hosting many per process keeps
the DDS participant count to a few (Fast DDS on one host copes with about a
hundred) and lets one executor serve them all.
"""

import argparse
import sys

from stig_interfaces_py.process import node_process
from stig_mission.scenario import parse_child_args
from stig_swarm_drone.drone_node import DroneHost
from stig_swarm_drone.mission_node import MissionHost


def drone_range(text: str) -> range:
    """'0-24' -> range(0, 25); '7' -> range(7, 8)."""
    try:
        first, _, last = text.partition("-")
        ids = range(int(first), int(last or first) + 1)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a drone range like 0-24: {text!r}") from None
    if len(ids) == 0 or ids.start < 0:
        raise argparse.ArgumentTypeError(f"empty or negative drone range: {text!r}")
    return ids


def main(argv=None) -> int:
    parsed = parse_child_args("stig_swarm_drone.host", __doc__.splitlines()[0], argv, lambda parser: (
        parser.add_argument("--drones", required=True, type=drone_range, help="drone ids, e.g. 0-24")))
    if parsed is None:
        return 2
    args, config = parsed
    if args.drones.stop > config["drones"]:
        print(f"stig_swarm_drone.host: error: drones {args.drones.start}-{args.drones.stop - 1} "
              f"exceed the scenario's {config['drones']}", file=sys.stderr)
        return 2

    with node_process() as process:
        host = (MissionHost if config["scenario"] == "firefighting" else DroneHost)(config, args.drones)
        for node in host.all_nodes:
            process.add(node)
        process.spin(after_each=host.flush_if_stalled)
    return 0


if __name__ == "__main__":
    sys.exit(main())
