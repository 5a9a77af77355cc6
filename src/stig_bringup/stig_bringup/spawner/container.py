"""Several of the graph's executables in one process, as a ROS 2 component
container holds composable nodes:

    python -m stig_bringup.spawner.container --parts world,fire --config RUN/scenario.yaml ...

Each part is one executable's body (world: stig_signal_world, fire:
stig_fire_sim, supervisor: stig_mission.supervisor_node, host:
stig_swarm_drone.host), with its own options; the nodes, their names and
topics are those the executables make alone, on one executor. The process
ends once every part that ends is done (the host's part ends with the
others), and prints one {"result": ...} with every part's entries. The
spawner puts the nodes that share a CPU in one process: the world with the
fire, the supervisor with the first drone host (docs/design.md,
"Processes").
"""

import sys

from stig_fire_sim import __main__ as fire_process
from stig_interfaces_py.runtime.process import run_node_process, spin_parts
from stig_mission import supervisor_node as supervisor_process
from stig_signal_world import __main__ as world_process
from stig_swarm_drone import host as host_process

PARTS = {
    "world": world_process,
    "fire": fire_process,
    "supervisor": supervisor_process,
    "host": host_process,
}
EXECUTABLE = "stig_bringup.spawner.container"


def parts_of(argv: list[str]) -> list[str] | None:
    """The names after --parts, if every one is a part, else None."""
    for k, arg in enumerate(argv):
        if arg.startswith("--parts"):
            text = arg.partition("=")[2] if "=" in arg else (argv[k + 1 : k + 2] or [""])[0]
            names = text.split(",")
            return names if names and set(names) <= PARTS.keys() else None
    return None


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    names = parts_of(argv)
    if names is None:
        print(
            f"{EXECUTABLE}: error: --parts takes a comma-separated list of {', '.join(PARTS)}",
            file=sys.stderr,
        )
        return 2

    def add_arguments(parser) -> None:
        parser.add_argument("--parts", help="the executables to run in this process")
        for name in names:
            PARTS[name].add_arguments(parser)

    def body(process, args, config) -> dict:
        return spin_parts(process, [PARTS[name].start(process, args, config) for name in names])

    return run_node_process(EXECUTABLE, __doc__.splitlines()[0], body, argv, add_arguments)


if __name__ == "__main__":
    sys.exit(main())
