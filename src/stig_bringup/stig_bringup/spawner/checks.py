"""The spawner's input checks: everything it refuses before it starts a
process, each with one line that names the problem (exit status 2)."""

import os
import socket
import time

from stig_bringup.spawner.scenario import load_scenario
from stig_interfaces_py.model.config import ScenarioError
from stig_interfaces_py.runtime.graph_lock import DomainBusy, domain_id, take_domain_lock
from stig_interfaces_py.runtime.readiness import parse_drone_range
from stig_interfaces_py.runtime.signing import KeyFileError, read_key
from stig_interfaces_py.wire.topics import CLOCK
from stig_swarm_drone.avoidance import Needs, avoidance_rule

# How long the probe for a graph on another machine listens for its /clock:
# a graph on this machine is refused at once by the domain lock.
GRAPH_PROBE_S = 1.0


class InputError(ValueError):
    """Input the spawner refuses; the message names the problem."""


def checked_config(args) -> dict:
    """The run's configuration: the scenario with the command line's
    overrides, checked with the options that must agree with it
    (args.remote_drones becomes the range it names)."""
    overrides = {
        "drones": args.drones,
        "speed": args.speed,
        "freq": args.freq,
        "max_sim_time": args.max_sim_time,
        "seed": args.seed,
        "dimensions": args.dimensions,
        "swarm": {"avoidance": args.ca},
    }
    try:
        config = load_scenario(args.scenario, overrides)
        rule = avoidance_rule(config)  # a rule that does not load stops the run here
    except ScenarioError as err:
        raise InputError(str(err)) from None
    if rule.needs is Needs.NEIGHBOURS and args.engine == "ros":
        # A drone node knows only its own state and samples.
        raise InputError(
            f"collision avoidance '{rule.name}' needs {rule.needs}: it runs on --engine "
            "inprocess only"
        )
    if args.remote_drones is not None:
        args.remote_drones = _remote_drones(args.remote_drones, config["drones"], args.engine)
    _check_signing(args)
    if args.foxglove is not None:
        if args.engine != "ros":
            raise InputError("--foxglove serves the graph's topics: it needs --engine ros")
        problem = port_problem(args.foxglove_host, args.foxglove)
        if problem:
            raise InputError(f"--foxglove {args.foxglove}: {problem}")
    local = config["drones"] - len(args.remote_drones or ())
    if args.processes is not None and not 1 <= args.processes <= max(1, local):
        raise InputError(
            "--processes must be between 1 and the number of drones this machine hosts "
            f"({local}), got {args.processes}"
        )
    return config


def _remote_drones(text: str, drones: int, engine: str) -> range:
    try:
        remote = parse_drone_range(text)
    except ValueError:
        raise InputError(f"--remote-drones: not a drone range like 50-99: {text!r}") from None
    if remote.stop > drones or engine != "ros":
        raise InputError(
            f"--remote-drones {remote.start}-{remote.stop - 1} needs --engine ros and drones "
            f"among the scenario's {drones}"
        )
    return remote


def port_problem(host: str, port: int) -> str | None:
    """Why the live view could not listen on host:port, or None."""
    if not 1 <= port <= 65535:
        return "a port is between 1 and 65535"
    try:
        with socket.create_server((host, port)):
            return None
    except OSError as err:
        return f"cannot listen on {host}:{port}: {err.strerror or err}"


def take_the_domain():
    """The domain's lock, once no other graph is found on the domain: on
    this machine by its lock, on another by a /clock publisher."""
    try:
        domain_lock = take_domain_lock()
    except DomainBusy as err:
        raise InputError(str(err)) from None
    if graph_already_running():
        domain_lock.close()
        raise InputError(
            f"another graph is running on ROS_DOMAIN_ID={domain_id()} (a /clock publisher was "
            "found); stop it, or give this run its own ROS_DOMAIN_ID"
        )
    return domain_lock


def graph_already_running(wait_s: float = GRAPH_PROBE_S) -> bool:
    """Whether a node publishes /clock on this ROS domain (a graph on another
    machine, or a bag playing its clock), within wait_s of discovery."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node(
            "spawn_swarm_probe",
            context=context,
            enable_rosout=False,
            start_parameter_services=False,
        )
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            if node.count_publishers(CLOCK):
                return True
            time.sleep(0.05)
        return False
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def _check_signing(args) -> None:
    """A key file the graph can sign with, before any process starts."""
    if args.key_file is None and not args.unsigned:
        return
    if args.engine != "ros":
        raise InputError(
            "--key-file and --unsigned sign the graph's lockstep: they need --engine ros"
        )
    if args.key_file is not None and args.unsigned:
        raise InputError("--key-file and --unsigned contradict each other: choose one")
    if args.key_file is not None:
        try:
            read_key(args.key_file)
        except KeyFileError as err:
            raise InputError(str(err)) from None
