"""The stig-swarm graph with ROS 2 launch, for a full ROS 2 Jazzy install:

    ros2 launch stig_bringup swarm.launch.py [scenario:=firefighting] [drones:=100]
        [speed:=10] [freq:=30] [hosts:=0] [output:=runs/launch] [key_file:=PATH]

It starts the nodes spawn_swarm.py starts (world, drone hosts and, on the
mission, supervisor and fire), each executable in a process of its own (the
spawner runs the fire in the world's process and the supervisor in the
first host's: docs/design.md, "Processes"), from the same scenario resolved the same way
and written to OUTPUT/scenario.yaml, so `--scenario OUTPUT/scenario.yaml`
re-runs it with the spawner. The spawner also gathers the results, draws
the pictures and writes the recording; under launch each process prints its
own result line, and the launch ends when the world does. hosts:=0 chooses
as the spawner does. The world holds the ROS domain's lock, so a second
graph on the domain exits at once. Every process signs the lockstep with
the key of key_file:=, or with a new one in OUTPUT/lockstep.key.
"""

import os
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from stig_bringup.spawner.deployment import default_processes, graph_environment, split_drones
from stig_bringup.spawner.outputs import new_key
from stig_bringup.spawner.scenario import load_scenario
from stig_interfaces_py.model.choices import ScenarioKind
from stig_interfaces_py.model.config import save_config

ARGUMENTS = {
    "scenario": ("firefighting", "a shipped scenario (firefighting, crossing) or a YAML file"),
    "drones": ("", "swarm size N (default: the scenario's)"),
    "speed": ("", "cruise speed v, m/s (default: the scenario's)"),
    "freq": ("", "sampling and control frequency f, Hz (default: the scenario's)"),
    "hosts": (
        "0",
        "drone host processes (0: one per 200 drones, at most 4 and one per CPU)",
    ),
    "output": ("runs/launch", "folder for scenario.yaml and the world's trajectory.npy"),
    "key_file": ("", "the lockstep's 32-byte key (default: a new one in OUTPUT/lockstep.key)"),
}


def _graph(context):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    overrides = {
        "drones": int(value["drones"]) if value["drones"] else None,
        "speed": float(value["speed"]) if value["speed"] else None,
        "freq": float(value["freq"]) if value["freq"] else None,
    }
    config = load_scenario(value["scenario"], overrides)
    output = Path(value["output"])
    output.mkdir(parents=True, exist_ok=True)
    config_file = str(output / "scenario.yaml")
    save_config(config, output / "scenario.yaml")
    key_file = value["key_file"] or str(new_key(output))
    env = {name: os.environ.get(name, default) for name, default in graph_environment().items()}
    hosts = int(value["hosts"]) or default_processes(config["drones"])

    def node(package, executable, *arguments, **options):
        return Node(
            package=package,
            executable=executable,
            output="screen",
            additional_env=env,
            arguments=["--config", config_file, "--key-file", key_file, *arguments],
            **options,
        )

    # The run is over when the world is: the launch then stops the others.
    nodes = [
        node(
            "stig_signal_world",
            "world",
            "--trajectory",
            str(output / "trajectory.npy"),
            on_exit=Shutdown(),
        )
    ]
    if ScenarioKind.of(config).mission:
        nodes += [node("stig_mission", "supervisor"), node("stig_fire_sim", "fire")]
    nodes += [
        node("stig_swarm_drone", "host", "--drones", f"{ids.start}-{ids.stop - 1}")
        for ids in split_drones(config["drones"], hosts)
    ]
    return nodes


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            *(
                DeclareLaunchArgument(name, default_value=default, description=text)
                for name, (default, text) in ARGUMENTS.items()
            ),
            OpaqueFunction(function=_graph),
        ]
    )
