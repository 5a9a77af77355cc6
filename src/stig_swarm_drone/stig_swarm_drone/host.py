"""A drone host process: many drone nodes, their field shard, one EventsExecutor.

    python -m stig_swarm_drone.host --config RUN/scenario.yaml --drones 0-24
    (installed as `stig-drone-host`; `ros2 run stig_swarm_drone host`)

Every drone is still its own node in the graph; hosting many per process keeps
the DDS participant count to a few (Fast DDS on one host copes with about a
hundred) and lets one executor serve them all. The process's field shard
(stig_signal_world.shard_node, the radio emulation) computes its drones'
signals from the world's one broadcast a tick; it is the only module of
this package that imports the world's (test_packaging). The process prints one JSON
line {"result": ...} (its peak memory) when it ends; a collision-avoidance
rule that fails ends it early, the result's `failure` naming the rule and
the drone.
"""

import argparse
import sys

from rclpy.node import Node

from stig_interfaces_py.model.choices import ScenarioKind
from stig_interfaces_py.runtime.process import (
    Part,
    UsageError,
    declare_run_parameters,
    run_node_process,
    spin_parts,
)
from stig_interfaces_py.runtime.readiness import drone_range_text, parse_drone_range
from stig_interfaces_py.runtime.signing import Signing
from stig_signal_world.shard_node import FieldShard
from stig_swarm_drone.avoidance import RuleFailure
from stig_swarm_drone.drone_node import DroneHost, Host
from stig_swarm_drone.mission_node import MissionHost


def drone_range(text: str) -> range:
    try:
        return parse_drone_range(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a drone range like 0-24: {text!r}") from None


def add_arguments(parser) -> None:
    parser.add_argument("--drones", required=True, type=drone_range, help="drone ids, e.g. 0-24")


def host_nodes(config: dict, ids, signing: Signing, **node_kwargs) -> tuple[Host, FieldShard]:
    """The drone host of the scenario's kind for drones `ids`, and its field shard."""
    shard = FieldShard(config, ids, signing, **node_kwargs)
    kind = MissionHost if ScenarioKind.of(config).mission else DroneHost
    return kind(config, ids, shard, signing, **node_kwargs), shard


def process_nodes(host: Host, shard: FieldShard) -> list[Node]:
    """Every node of a host's process."""
    return [host.host_node, shard, *host.nodes]


def start(process, args, config) -> Part:
    """The host's nodes on `process`; they run until the process is
    signalled (or a rule fails), and their result."""
    if args.drones.stop > config["drones"]:
        raise UsageError(
            f"drones {args.drones.start}-{args.drones.stop - 1} exceed the scenario's "
            f"{config['drones']}"
        )
    host, shard = host_nodes(config, args.drones, process.signing)
    for node in process_nodes(host, shard):
        process.add(node)
    declare_run_parameters(
        host.host_node, config, args.config, drone_range=drone_range_text(args.drones)
    )

    def finish(failure: RuleFailure | None) -> dict:
        return {
            "drones": drone_range_text(args.drones),
            "dropped": host.drones.ids[host.dropped].tolist(),
            "field_ticks": shard.computed,
            "field_rejected": shard.rejected,
            **({} if failure is None else {"failure": str(failure)}),
        }

    return Part(finish, poll=host.poll, stops=(RuleFailure,))


def run(process, args, config) -> dict:
    return spin_parts(process, [start(process, args, config)])


def main(argv=None) -> int:
    return run_node_process(
        "stig_swarm_drone.host", __doc__.splitlines()[0], run, argv, add_arguments
    )


if __name__ == "__main__":
    sys.exit(main())
