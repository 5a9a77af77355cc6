"""The world process: python -m stig_signal_world --config RUN/scenario.yaml
(installed as `stig-world`; `ros2 run stig_signal_world world`)

Speaks to its parent (the spawner) in JSON lines on stdout: {"progress": ...}
about twice a second, then one {"result": ...} when the run ends or is
interrupted (SIGINT/SIGTERM). Logs go to stderr. Only one graph runs on a
ROS domain of a machine: the world holds the domain's lock (graph_lock) for
as long as it runs, or keeps the one the spawner took and handed it.
"""

import sys
import time

import numpy as np

from stig_interfaces_py.runtime.graph_lock import hold_domain_lock
from stig_interfaces_py.runtime.process import (
    Part,
    declare_run_parameters,
    emit,
    run_node_process,
    spin_parts,
)
from stig_signal_world.world_node import WorldNode

PROGRESS_PERIOD_S = 0.5


def progress(node: WorldNode) -> dict:
    w = node.world
    mission = (
        {"phase": node.phase, "burning_area_m2": node.burning_area_m2} if node.mission else {}
    )
    return {
        "tick": w.tick,
        "sim_time_s": w.tick / node.freq,
        "collisions": w.collisions.total,
        "flying": len(w.flying),
        "lost": int(w.lost.sum()),
        **mission,
    }


def add_arguments(parser) -> None:
    parser.add_argument("--real-time", action="store_true", help="pace the clock to wall time")
    parser.add_argument(
        "--trajectory", help="write every drone's (x, y) at every tick here (.npy) at the end"
    )


def start(process, args, config) -> Part:
    """The world node on `process`, reporting its progress; its result
    once it is done."""
    lock = hold_domain_lock()
    last_report = [0.0]

    def report(node: WorldNode) -> None:
        now = time.monotonic()
        if now - last_report[0] >= PROGRESS_PERIOD_S:
            last_report[0] = now
            emit("progress", progress(node))
            node.publish_metrics()
            node.check_writers()

    node = process.add(
        WorldNode(config, real_time=args.real_time, on_progress=report, signing=process.signing)
    )
    declare_run_parameters(node, config, args.config)

    def finish(_error) -> dict:
        node.stop()
        node.publish_metrics()
        if args.trajectory:
            np.save(args.trajectory, np.stack(node.world.trajectory))
        lock.close()
        return {**node.summary(), "first_tick_epoch": node.first_tick_wall}

    return Part(finish, done=lambda: node.done)


def run(process, args, config) -> dict:
    return spin_parts(process, [start(process, args, config)])


def main(argv=None) -> int:
    return run_node_process("stig_signal_world", __doc__.splitlines()[0], run, argv, add_arguments)


if __name__ == "__main__":
    sys.exit(main())
