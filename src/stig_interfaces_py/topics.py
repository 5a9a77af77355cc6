"""Topic and node names of the stig-swarm graph.

Drone nodes use relative names inside their namespace /drone_NNN, so a drone
node's `signal` resolves to /drone_NNN/signal.
"""

CLOCK = "/clock"
WORLD_METRICS = "/world/metrics"
FIRE_TEMPERATURE = "/fire/temperature"
FIRE_STATUS = "/fire/status"
FIRE_WATER_DROPS = "/fire/water_drops"
MISSION_PHASE = "/mission/phase"
# Every drone host's answers to the world, one message per host and tick.
DRONE_POSES = "/drone_poses"

# Relative to a drone's namespace.
SIGNAL = "signal"
REPORT = "report"  # a drone's mission status, to the supervisor
COMMAND = "command"  # the supervisor's phase, landing command and swarm best, to one drone


def drone_namespace(drone_id: int) -> str:
    return f"/drone_{drone_id:03d}"


def drone_topic(drone_id: int, relative: str) -> str:
    return f"{drone_namespace(drone_id)}/{relative}"


def per_drone_publishers(node, msg_type, relative: str, drones: int, qos) -> list:
    """One publisher per drone on /drone_NNN/<relative>, for a node that talks to every drone."""
    return [node.create_publisher(msg_type, drone_topic(i, relative), qos) for i in range(drones)]


def per_drone_subscriptions(node, msg_type, relative: str, drones: int, qos, callback) -> list:
    """One raw subscription per drone on /drone_NNN/<relative>; callback(i, raw bytes)."""
    return [node.create_subscription(msg_type, drone_topic(i, relative), lambda raw, i=i: callback(i, raw), qos,
                                     raw=True)
            for i in range(drones)]
