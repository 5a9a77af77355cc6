"""QoS profiles of the graph's streams (all keep-last)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _keep_last(depth: int, reliability=ReliabilityPolicy.RELIABLE,
               durability=DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability, durability=durability)


# The lockstep has one message in flight per drone and direction, and a
# late answer is asked for again, so it needs no acknowledgements: best
# effort takes a quarter off every message's CPU (no heartbeats, acknacks or
# resend timers in Fast DDS). Subscribe with best effort (or the sensor-data
# profile) to hear these topics.
LOCKSTEP = _keep_last(2, ReliabilityPolicy.BEST_EFFORT)


def ask_again_after(first_tick: bool, tick_wall_s: float) -> float:
    """Wall time (s) after which a lockstep answer still missing is asked for
    again: 0.25 s, or four ticks' time for a swarm whose ticks take longer.
    At the first tick 20 ms: a best-effort message that reaches a reader
    before the reader has matched its writer is dropped, and that happens at
    the first tick of most runs."""
    return max(0.02 if first_tick else 0.25, 4.0 * tick_wall_s)


def lockstep_gather(drones: int) -> QoSProfile:
    """The world's reader of /drone_poses, which every host writes to: it
    keeps as many messages as can be in flight in a round of the lockstep
    (one per host, or, asked again, one per drone)."""
    return _keep_last(max(2, drones), ReliabilityPolicy.BEST_EFFORT)

# /clock: reliable so a best-effort or reliable subscriber both match.
CLOCK = _keep_last(1)

# Best effort matches any /clock publisher, reliable or not.
CLOCK_SUBSCRIPTION = _keep_last(1, ReliabilityPolicy.BEST_EFFORT)

# The fire field: only the newest matters, and a drone host that joins late
# still gets it (the fire publishes its first field before any host exists).
FIELD = _keep_last(1, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The mission phase: late joiners get the current one.
PHASE = _keep_last(1, durability=DurabilityPolicy.TRANSIENT_LOCAL)

METRICS = _keep_last(10)
