"""QoS profiles of the graph's streams (all keep-last)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _keep_last(
    depth: int, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=durability,
    )


# The lockstep has one message in flight per drone (or host) and direction,
# and a late answer is asked for again, so it needs no acknowledgements: best
# effort takes a quarter off every message's CPU (no heartbeats, acknacks or
# resend timers in Fast DDS). Subscribe with best effort (or the sensor-data
# profile) to hear these topics. A reader keeps a burst of messages, so that a
# repeat, or a flood from a node that is not the graph's (test_signing's
# sends ten a topic back to back, 100,000 a second), cannot push the one it
# waits for out before its callback runs: Fast DDS holds only what arrives.
LOCKSTEP = _keep_last(128, ReliabilityPolicy.BEST_EFFORT)


def lockstep_gather(writers: int) -> QoSProfile:
    """A reader that every host writes to (/drone_poses, /drone_reports): it
    keeps as many messages as can be in flight in a round of the lockstep
    (one per host, or, asked again, one per drone), and a burst."""
    return _keep_last(max(LOCKSTEP.depth, writers), ReliabilityPolicy.BEST_EFFORT)


# /clock: reliable so a best-effort or reliable subscriber both match.
CLOCK = _keep_last(1)

# The fire field: only the newest matters, and a drone host that joins late
# still gets it (the fire publishes its first field before any host exists).
FIELD = _keep_last(1, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The mission phase: late joiners get the current one. Its readers keep a few,
# as the lockstep's do: the world and the fire wait for each tick's phase,
# which is not asked again, so a stray message must not push it out.
PHASE = _keep_last(1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
PHASE_READER = _keep_last(LOCKSTEP.depth, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def ready(writers: int) -> QoSProfile:
    """/lockstep/ready: each participant's one announcement, kept for readers
    that join later (transient local keeps each writer's last sample)."""
    return _keep_last(max(1, writers), durability=DurabilityPolicy.TRANSIENT_LOCAL)


METRICS = _keep_last(10)
