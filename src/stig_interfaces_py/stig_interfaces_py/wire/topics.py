"""Topic, node and frame names of the stig-swarm graph.

Drone nodes use relative names inside their namespace /drone_NNN, so a drone
node's `signal` resolves to /drone_NNN/signal.
"""

# Every stream's frame: the domain's south-west corner, x east, y north, z up, metres.
FRAME = "world"

CLOCK = "/clock"
WORLD_METRICS = "/world/metrics"
FIRE_TEMPERATURE = "/fire/temperature"
FIRE_STATUS = "/fire/status"
FIRE_WATER_DROPS = "/fire/water_drops"
# What the fire measures for drones: each host asks where its drones are, the fire answers.
FIRE_PROBES = "/fire/probes"
FIRE_READINGS = "/fire/readings"
MISSION_PHASE = "/mission/phase"
# The supervisor's decision for a tick, to every drone host.
MISSION_COMMAND = "/mission/command"
# Every drone host's answers, one message per host and tick: poses to the world,
# reports to the supervisor.
DRONE_POSES = "/drone_poses"
DRONE_REPORTS = "/drone_reports"
# Each lockstep participant says here that its endpoints have matched (the start-up handshake).
LOCKSTEP_READY = "/lockstep/ready"
# The world's tick to the drone hosts' field shards: every asked drone's pose, from which
# each shard computes its own drones' signals (the radio emulation, beside the drones).
LOCKSTEP_FIELD = "/lockstep/field"
# For viewers (the recording, the live view, RViz), outside the lockstep.
TF_STATIC = "/tf_static"
SWARM_POSES = "/swarm/poses"
SWARM_MARKERS = "/swarm/markers"
FIRE_GRID = "/fire/grid"

# Relative to a drone's namespace.
SIGNAL = "signal"


def drone_namespace(drone_id: int) -> str:
    return f"/drone_{drone_id:03d}"


def drone_topic(drone_id: int, relative: str) -> str:
    return f"{drone_namespace(drone_id)}/{relative}"


def host_node_name(first: int, last: int) -> str:
    return f"drone_host_{first:03d}_{last:03d}"


def field_shard_name(first: int, last: int) -> str:
    """The node of a drone host's process that computes its drones' field."""
    return f"field_shard_{first:03d}_{last:03d}"
