"""spawn_swarm: runs one scenario, on the ROS graph or in process, and writes
its results.

With --engine ros (the default) it starts the world, the drone hosts and, on
the mission, the supervisor and the fire as separate OS processes, follows
the world's progress, and stops every child when the run ends, fails or is
interrupted (supervision). Input it cannot run is refused before anything
starts (checks); what the run leaves is written at the end (outputs).
"""

import argparse
import signal
import sys
import time
from pathlib import Path

from stig_bringup.spawner.checks import InputError, checked_config, take_the_domain
from stig_bringup.spawner.outputs import (
    PROG,
    RESULTS,
    prepare_output,
    print_summary,
    write_results,
    write_views,
)
from stig_bringup.spawner.runs import run_in_this_process, run_ros
from stig_bringup.views.animation import ANIMATION
from stig_bringup.views.live_view import FOXGLOVE_PORT
from stig_interfaces_py.model.config import AVOIDANCE_METHODS, DIMENSIONS, shipped_scenarios


def _what_runs(p: argparse.ArgumentParser) -> None:
    p.add_argument("-n", "--drones", type=int, help="number of drones N (scenario default: 100)")
    p.add_argument("--speed", type=float, help="cruise speed v, m/s")
    p.add_argument("--freq", type=float, help="signal sampling and control frequency f, Hz")
    p.add_argument(
        "--scenario",
        default="firefighting",
        help=f"shipped scenario ({', '.join(shipped_scenarios())}) or a YAML file "
        "(default: firefighting)",
    )
    p.add_argument(
        "--processes",
        type=int,
        help="drone host processes (default: one per 200 drones, at most 4 and one per CPU)",
    )
    p.add_argument(
        "--remote-drones",
        metavar="FIRST-LAST",
        help="drones whose host runs on another machine, which joins the graph with "
        "`stig-drone-host --config OUTPUT/scenario.yaml --drones FIRST-LAST` "
        "(see docs/deployment.md)",
    )
    p.add_argument(
        "--engine",
        choices=("ros", "inprocess"),
        default="ros",
        help="ros: the distributed graph (default); inprocess: all drones in one numpy loop",
    )
    p.add_argument(
        "--ca",
        metavar="RULE",
        help="collision-avoidance rule: stigmergy (default), or the baselines "
        f"{', '.join(AVOIDANCE_METHODS[1:])} (those that know their neighbours: --engine "
        "inprocess), or another installed rule, or module:factory (docs/plugins.md)",
    )
    p.add_argument(
        "--max-sim-time", type=float, help="simulated seconds after which the run stops"
    )
    p.add_argument("--seed", type=int, help="seed of the start jitter and of a stochastic U")
    p.add_argument(
        "--dimensions",
        type=int,
        choices=DIMENSIONS,
        help="2: the paper's plane (scenario default); 3: drones in a volume",
    )


def _how_it_is_signed(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--key-file",
        type=Path,
        help="sign the lockstep with this 32-byte key (default: a new one in "
        "OUTPUT/lockstep.key); a host on another machine needs a copy (docs/security.md)",
    )
    p.add_argument(
        "--unsigned",
        action="store_true",
        help="sign nothing and take unsigned lockstep messages, for tools of your own that "
        "drive the lockstep (docs/security.md)",
    )


def _how_to_watch(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--output", type=Path, help="output folder (default: runs/<scenario>-n<N>-<time>)"
    )
    p.add_argument(
        "--real-time", action="store_true", help="pace the clock to wall time, for watching live"
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        type=int,
        const=FOXGLOVE_PORT,
        metavar="PORT",
        help=f"serve the run live over the Foxglove WebSocket protocol (default port "
        f"{FOXGLOVE_PORT}), and its markers on ROS topics for RViz (--engine ros)",
    )
    p.add_argument(
        "--foxglove-host",
        default="127.0.0.1",
        help="the address the live view binds (default 127.0.0.1: this machine only)",
    )
    p.add_argument(
        "--animation",
        action="store_true",
        help=f"also draw the run from its recording into {ANIMATION} (the default mission: "
        "about 25 s more; scripts/replay.py does it later)",
    )


def parse_args(argv):
    p = argparse.ArgumentParser(prog=PROG, description="Run a stigmergic drone swarm scenario.")
    _what_runs(p)
    _how_it_is_signed(p)
    _how_to_watch(p)
    return p.parse_args(argv)


def fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def _default_output(config: dict) -> Path:
    return (
        Path("runs") / f"{config['scenario']}-n{config['drones']}-{time.strftime('%Y%m%d-%H%M%S')}"
    )


def _results(config: dict, args, summary: dict, launch_time: float, received: list) -> dict:
    """results.json: what ran, then the engine's summary."""
    first_tick = summary.pop("first_tick_epoch", None)
    summary["startup_s"] = None if first_tick is None else first_tick - launch_time
    results = {
        "drones": config["drones"],
        "speed": config["speed"],
        "freq": config["freq"],
        "scenario": args.scenario,
        "engine": args.engine,
        "seed": config["seed"],
        "dimensions": config["dimensions"],
        "avoidance": config["swarm"]["avoidance"],
        **summary,
    }
    results["interrupted"] = bool(received) or summary.get("interrupted", False)
    return results


def main(argv=None) -> int:
    launch_time = time.time()
    args = parse_args(argv)
    try:
        config = checked_config(args)
        domain_lock = take_the_domain() if args.engine == "ros" else None
        output = args.output or _default_output(config)
        try:
            prepare_output(config, output)
        except OSError as err:
            raise InputError(
                f"cannot write to output folder {output}: {err.strerror or err}"
            ) from None
    except InputError as err:
        return fail(str(err))

    # Ctrl-C or SIGTERM: the run stops, and what it has so far is written.
    received = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: received.append(signum))
    try:
        if args.engine == "ros":
            summary = run_ros(config, args, output, domain_lock, received)
        else:
            summary = run_in_this_process(config, output, received)
    except RuntimeError as err:
        return fail(str(err))
    results = _results(config, args, summary, launch_time, received)
    path = output / RESULTS
    write_results(path, results)
    write_views(config, output, results, args.animation)
    print_summary(results, path)
    if received:
        return 128 + received[0]
    return 1 if "failure" in results else 0
