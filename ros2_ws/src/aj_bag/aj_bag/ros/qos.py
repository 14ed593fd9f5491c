"""The recorder's and replay's QoS rules (aj_bag's nodes), beside the graph's profiles in
aj_ros.node_qos: the ROS side of recording, beside the recorder and replay, out of the pure
bag library.

The named profiles (`COMMAND`, `EVENT`, `DECISION`, `DECISION_SUB`, `LATCHED`, `SENSOR`, `CLOCK`)
and the matching rule `matches` are imported from `aj_ros.node_qos`, the one module that chooses
them, and re-exported here for the recorder and replay.

Matching (recorder): a subscription matches a publisher only if it asks for no more than the
publisher offers (reliable > best effort, transient local > volatile). Like rosbag2, the recorder
asks for reliable / transient local only when every publisher of the topic offers it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from aj_ros.node_qos import (CLOCK, COMMAND, DECISION, DECISION_SUB, EVENT,  # noqa: F401
                             LATCHED, SENSOR, matches)

# Queue of the recorder's (and replay's) endpoints: deep, so a burst is never overwritten.
RECORD_DEPTH = 1000


def subscription_for(offered: Sequence[QoSProfile], depth: int = RECORD_DEPTH) -> QoSProfile:
    """The QoS a recording subscription asks for to match every offered publisher profile.

    Reliable only if every publisher is reliable; transient local only if every publisher is
    (then the depth covers the largest latched history); best effort / volatile otherwise.
    """
    offered = list(offered)
    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    if latched:
        depth = max([depth] + [q.depth for q in offered
                               if q.history == HistoryPolicy.KEEP_LAST])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=(ReliabilityPolicy.RELIABLE if reliable
                     else ReliabilityPolicy.BEST_EFFORT),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                    else DurabilityPolicy.VOLATILE))


def _qos_time(duration: Duration) -> QosTime:
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return QosTime(sec, nsec)


def _enum(cls, value, default):
    try:
        return cls(int(value))
    except (ValueError, TypeError):
        return default


def to_bag_qos(profile: QoSProfile) -> Qos:
    """rclpy QoSProfile -> rosbags Qos (the enums share rmw's numbers)."""
    return Qos(
        history=_enum(QosHistory, profile.history, QosHistory.UNKNOWN),
        depth=int(profile.depth),
        reliability=_enum(QosReliability, profile.reliability, QosReliability.UNKNOWN),
        durability=_enum(QosDurability, profile.durability, QosDurability.UNKNOWN),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=_enum(QosLiveliness, profile.liveliness, QosLiveliness.UNKNOWN),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def publisher_for(recorded: Iterable[Qos], depth: int = RECORD_DEPTH) -> QoSProfile:
    """The QoS a replay publisher offers for a topic recorded with these publisher profiles.

    Transient local if any recorded publisher was (latched topics stay latched), else volatile;
    reliable unless every recorded publisher was best effort (reliable matches both kinds of
    subscriber). Depth: `depth` (latched: the largest recorded latched depth, at least 1).
    """
    recorded = list(recorded)
    latched = [q for q in recorded if q.durability == QosDurability.TRANSIENT_LOCAL]
    best_effort = bool(recorded) and all(
        q.reliability == QosReliability.BEST_EFFORT for q in recorded)
    if latched:
        depth = max([1] + [q.depth for q in latched if q.depth > 0])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=(ReliabilityPolicy.BEST_EFFORT if best_effort
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                    else DurabilityPolicy.VOLATILE),
        liveliness=LivelinessPolicy.AUTOMATIC)
