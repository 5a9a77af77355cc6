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

# Relative to a drone's namespace.
SIGNAL = "signal"
POSE = "pose"
REPORT = "report"  # a drone's mission status, to the supervisor
COMMAND = "command"  # the supervisor's phase, landing command and swarm best, to one drone


def drone_namespace(drone_id: int) -> str:
    return f"/drone_{drone_id:03d}"


def drone_topic(drone_id: int, relative: str) -> str:
    return f"{drone_namespace(drone_id)}/{relative}"
