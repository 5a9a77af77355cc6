"""The world process: python -m stig_signal_world --config RUN/scenario.yaml

Speaks to its parent (the spawner) in JSON lines on stdout: {"progress": ...}
about twice a second, then one {"result": ...} when the run ends or is
interrupted (SIGINT/SIGTERM). Logs go to stderr.
"""

import sys
import time

import numpy as np

from stig_interfaces_py.process import emit, node_process
from stig_mission.scenario import parse_child_args
from stig_signal_world.world_node import WorldNode

PROGRESS_PERIOD_S = 0.5


def progress(node: WorldNode) -> dict:
    w = node.world
    mission = {"phase": node.phase, "burning_area_m2": node.burning_area_m2} if node.mission else {}
    return {"tick": w.tick, "sim_time_s": w.tick / node.freq, "collisions": w.collisions.count,
            "flying": len(w.flying), "lost": int(w.lost.sum()), **mission}


def main(argv=None) -> int:
    def add_arguments(parser):
        parser.add_argument("--real-time", action="store_true", help="pace the clock to wall time")
        parser.add_argument("--trajectory", help="write every drone's (x, y) at every tick here (.npy) at the end")

    parsed = parse_child_args("stig_signal_world", __doc__.splitlines()[0], argv, add_arguments)
    if parsed is None:
        return 2
    args, config = parsed

    last_report = [0.0]

    def report(node: WorldNode) -> None:
        now = time.monotonic()
        if now - last_report[0] >= PROGRESS_PERIOD_S:
            last_report[0] = now
            emit("progress", progress(node))
            node.publish_metrics()

    with node_process() as process:
        node = process.add(WorldNode(config, real_time=args.real_time, on_progress=report))
        process.spin(until=lambda: node.done)
        node.stop()
        node.publish_metrics()
        result = node.summary()
        result["first_tick_epoch"] = node.first_tick_wall
        result["interrupted"] = process.interrupted
        if args.trajectory:
            np.save(args.trajectory, np.stack(node.world.trajectory))
        emit("result", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
