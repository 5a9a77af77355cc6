"""What a run leaves in its output folder and prints.

The folder holds scenario.yaml (written before anything starts: every
parameter the run used), results.json, trajectory.npy, trajectories.png,
on the mission mission.png, recording/ (a rosbag2 recording in MCAP
storage), mission.gif with --animation, and, through the graph, logs/ (one
log per process) and lockstep.key (the run's signing key, for its user
alone, unless --key-file or --unsigned). docs/outputs.md says what each holds."""

import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np

from stig_bringup.views.animation import ANIMATION, write_animation
from stig_bringup.views.pictures import plot_mission, plot_trajectories
from stig_bringup.views.rosbag import write_recording
from stig_interfaces_py.model.config import save_config
from stig_interfaces_py.runtime.signing import write_key
from stig_mission.results import load_snapshots, load_timeline

PROG = "spawn_swarm.py"  # the name every line the spawner prints starts with
SCENARIO = "scenario.yaml"
RESULTS = "results.json"
TRAJECTORY = "trajectory.npy"
TRAJECTORIES_PICTURE = "trajectories.png"
MISSION_PICTURE = "mission.png"
RECORDING = "recording"
KEY = "lockstep.key"
# The mission's record (the supervisor's or the in-process engine's), read
# into mission.png and the recording, then removed.
SNAPSHOTS = "snapshots.npz"


def prepare_output(config: dict, output: Path) -> None:
    """The output folder with the run's scenario.yaml in it; OSError if it cannot be written."""
    output.mkdir(parents=True, exist_ok=True)
    save_config(config, output / SCENARIO)


def new_key(output: Path) -> Path:
    """A new signing key for the run, in its folder (an earlier run's is replaced)."""
    path = output / KEY
    path.unlink(missing_ok=True)
    write_key(path)
    return path


def write_results(path: Path, results: dict) -> None:
    """Written whole or not at all: a reader never sees half a file."""
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(json.dumps(results, indent=2) + "\n")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_views(config: dict, output: Path, results: dict, animation: bool) -> None:
    """The pictures and the recording from what the run left (the
    trajectory, the mission's record), and the animation if asked for."""
    timeline = None
    if (output / SNAPSHOTS).exists():
        plot_mission(config, load_snapshots(output / SNAPSHOTS), results, output / MISSION_PICTURE)
        timeline = load_timeline(output / SNAPSHOTS)
        (output / SNAPSHOTS).unlink()
    if not (output / TRAJECTORY).exists():
        return
    trajectory = np.load(output / TRAJECTORY)
    plot_trajectories(config, trajectory, results, output / TRAJECTORIES_PICTURE)
    # A run into a folder that holds an earlier one replaces its recording and animation.
    shutil.rmtree(output / RECORDING, ignore_errors=True)
    write_recording(
        output / RECORDING, config, trajectory, timeline, completed=results["completed"]
    )
    (output / ANIMATION).unlink(missing_ok=True)
    if animation:
        write_animation(output / RECORDING, output / ANIMATION, progress=sys.stderr.isatty())


def print_summary(results: dict, path: Path) -> None:
    """Four lines (five on the mission); the second reads like a row of the paper's Table 1."""
    v, f = results["speed"], results["freq"]
    c, t = results["collisions"], results["mission_duration_s"]
    if results["interrupted"]:
        state = "interrupted"
    else:
        state = "completed" if results["completed"] else "not completed"
    rate = results["ticks"] / results["wall_time_s"] if results["wall_time_s"] else float("nan")
    print(
        f"{results['scenario']}: {results['drones']} drones, engine {results['engine']} "
        f"({results['processes']} process{'es' if results['processes'] > 1 else ''}), {state}"
    )
    print(
        f"  v = {v:g} m/s, f = {f:g} Hz, f/v = {f / v:.2f} 1/m: collisions C = {c}, "
        f"duration T = {t:.2f} s, C/T = {c / t if t else 0:.3f} 1/s"
    )
    startup = (
        "never started"
        if results["startup_s"] is None
        else f"startup {results['startup_s']:.2f} s"
    )
    print(
        f"  landed {results['landed']}, lost {len(results['lost_drones'])}; "
        f"{results['ticks']} ticks in {results['wall_time_s']:.2f} s ({rate:.0f} ticks/s, "
        f"{results['real_time_factor'] or 0:.1f}x real time), {startup}"
    )
    if "phases" in results:
        phases = ", ".join(f"{p['phase']} {p['start_s']:.1f} s" for p in results["phases"])
        if "fire_extinguished" not in results:
            fire = "the fire's state unknown (its process reported nothing)"
        elif results["fire_extinguished"]:
            fire = "fire extinguished"
        else:
            fire = f"fire NOT extinguished ({results['burning_area_m2']:.0f} m^2 burning)"
        print(
            f"  phases: {phases}; {fire}; {results['water_drops']} water drops, "
            f"{results['recharges']} recharges"
        )
    pictures = (
        f"{TRAJECTORIES_PICTURE} and {MISSION_PICTURE}"
        if "phases" in results
        else TRAJECTORIES_PICTURE
    )
    if (path.parent / ANIMATION).exists():
        pictures += f", {ANIMATION}"
    print(f"  results: {path} (and {pictures}, recording/ for ros2 bag and Foxglove, beside it)")
