"""A run on either engine, as the spawner runs it: each returns the
summary that cli.main completes into results.json."""

import sys
import time
from pathlib import Path

from tqdm import tqdm

from stig_bringup.engine.inprocess import run_inprocess
from stig_bringup.spawner.deployment import default_processes
from stig_bringup.spawner.outputs import PROG, SCENARIO, SNAPSHOTS, TRAJECTORY, new_key
from stig_bringup.spawner.progress import Progress
from stig_bringup.spawner.shared_memory import remove_stale_shm, shm_files
from stig_bringup.spawner.supervision import RosRun
from stig_interfaces_py.runtime.process import peak_rss_mb


def _say(message: str) -> None:
    print(f"{PROG}: {message}", file=sys.stderr, flush=True)


def run_ros(config: dict, args, output: Path, domain_lock, received: list) -> dict:
    """The graph's processes, supervised until the run ends; what they reported."""
    shm_before = shm_files()
    remote = args.remote_drones or range(0)
    local = config["drones"] - len(remote)
    key_file = None if args.unsigned else (args.key_file or new_key(output))
    if remote:
        key = "" if key_file is None else f" --key-file {Path(key_file).resolve()}"
        _say(
            f"drones {remote.start}-{remote.stop - 1} wait for their host on another machine: "
            f"stig-drone-host --config {(output / SCENARIO).resolve()} "
            f"--drones {remote.start}-{remote.stop - 1}{key} (copy both files there; same "
            f"ROS_DOMAIN_ID; they are lost after lockstep.startup_timeout_s = "
            f"{config['lockstep']['startup_timeout_s']:g} s)"
        )
    foxglove = None if args.foxglove is None else (args.foxglove_host, args.foxglove)
    if foxglove is not None:
        _say(
            f"live view at ws://{foxglove[0]}:{foxglove[1]} (Foxglove: open a connection, "
            "Foxglove WebSocket; layout docs/foxglove/stig_swarm_layout.json); RViz: "
            "docs/rviz/stig_swarm.rviz"
        )
    run = RosRun(
        config,
        output,
        min(args.processes or default_processes(local), local),
        args.real_time,
        domain_lock,
        received,
        remote,
        foxglove,
        key_file,
    )
    try:
        run.follow()
    finally:
        run.stop()
        remove_stale_shm(shm_before)
    result = run.results()
    if run.failure:
        tqdm.write(f"{PROG}: error: {run.failure}", file=sys.stderr)
    return result


def run_in_this_process(config: dict, output: Path, received: list) -> dict:
    """The in-process engine, with the same progress and files as the graph's run."""
    progress = Progress(config)
    first_tick = time.time()
    last = [0.0]

    def on_progress(world, status):
        now = time.monotonic()
        if now - last[0] > 0.2:
            last[0] = now
            progress.update(
                world.tick / config["freq"],
                world.collisions.total,
                len(world.flying),
                int(world.lost.sum()),
                status(),
            )

    try:
        result = run_inprocess(
            config,
            on_progress,
            stop_requested=lambda: bool(received),
            trajectory=output / TRAJECTORY,
            record=output / SNAPSHOTS,
        )
    finally:
        progress.close()
    if "failure" in result:
        tqdm.write(f"{PROG}: error: {result['failure']}", file=sys.stderr)
    result["first_tick_epoch"] = first_tick
    result["processes"] = 1
    result["peak_rss_mb"] = {"spawner": peak_rss_mb()}
    return result
