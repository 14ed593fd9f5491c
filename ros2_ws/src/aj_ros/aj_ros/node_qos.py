"""QoS of the graph's topics, chosen on purpose and named in one place, and the one way every
node creates its publishers and subscriptions (:func:`publisher`, :func:`subscription`).

Node infrastructure (package aj_ros), not core: it imports rclpy, which no core imports. The
contract (docs/faults-and-qos.md, "QoS contract"): our publishers offer what late joiners and
lockstep need; our subscriptions ask for no more than an ordinary ROS publisher gives, so any
node can take a role of ours.

Publishers:
- `DECISION` (= `COMMAND`, `EVENT`; `cmd`, `<level>/proposed`, `<level>/verdict`, `strategy`,
  `root_option`, `step`, `episode`, `<level>/status`): reliable, transient local, keep last
  1000. A deep writer history, so a slow reader (the recorder) loses nothing; transient local,
  so a latching reader (the recorder, `ros2 topic echo --qos-durability transient_local`)
  still gets what was said before it matched.
- `SENSOR_PUB` (`scan`, `velocity`, `battery`, `recharge`, `odom`): reliable, volatile, keep
  last 10: reliable and best-effort readers both match; depth 10 because the last tick of an
  episode and tick 0 of the next share a stamp and are published back to back.
- `LATCHED` (`world`): reliable, transient local, keep last 1. `CLOCK` (`/clock`): reliable,
  volatile, keep last 1 (rclpy's TimeSource subscribes best effort).

Subscriptions (all volatile: a volatile publisher matches them):
- `DECISION_SUB`: reliable, keep last 1000. A message published before the reader matched is
  not replayed; the lockstep env re-publishes a tick it gets no command for, and every node
  answers a repeated tick with what it said for it (aj_agent.sync, the judge), so start-up
  losses are recovered with the same decisions.
- `LOCKSTEP_SENSOR`: reliable, keep last 10 (a lockstep decision needs the reading of its
  exact stamp). `SENSOR`: best effort, keep last 1 (realtime: newest only, the paper's
  depth-1 queue; a sensor-data publisher matches it).

Incompatible QoS: :func:`publisher` and :func:`subscription` register the incompatible-QoS
event of each endpoint; it logs one error line naming the topic, the peer nodes whose profile
cannot match (looked up by topic, as the event does not name them) and the policy. The events
fire under both executors of `aj_ros.node_main`.
"""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_policy_name_from_kind)


def _profile(depth, reliable=True, latched=False) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


DECISION = _profile(1000, latched=True)
COMMAND = DECISION
EVENT = DECISION
SENSOR_PUB = _profile(10)
LATCHED = _profile(1, latched=True)
CLOCK = _profile(1)
DECISION_SUB = _profile(1000)
LOCKSTEP_SENSOR = _profile(10)
SENSOR = _profile(1, reliable=False)


def matches(requested: QoSProfile, offered: QoSProfile) -> bool:
    """Whether a subscription with `requested` receives from a publisher with `offered`
    (reliable > best effort, transient local > volatile)."""
    if (requested.reliability == ReliabilityPolicy.RELIABLE
            and offered.reliability != ReliabilityPolicy.RELIABLE):
        return False
    if (requested.durability == DurabilityPolicy.TRANSIENT_LOCAL
            and offered.durability != DurabilityPolicy.TRANSIENT_LOCAL):
        return False
    return True


def unmatched_readers(node, publisher, profile: QoSProfile) -> int:
    """How many subscriptions that `node`'s graph knows on `publisher`'s topic, and that can
    receive `profile`, have not matched `publisher` yet (0: all of them get what it publishes
    from now on). Graph entries against matched endpoints: a volatile publisher loses to a
    known reader whatever it publishes before the two have matched."""
    known = sum(1 for info in node.get_subscriptions_info_by_topic(publisher.topic_name)
                if matches(info.qos_profile, profile))
    return max(0, known - publisher.get_subscription_count())


def describe(profile: QoSProfile) -> str:
    """'reliable, transient local' and the like."""
    return (f'{profile.reliability.name.lower().replace("_", " ")}, '
            f'{profile.durability.name.lower().replace("_", " ")}')


#: How long the incompatible-QoS line waits for the peers' node names [s]: the graph knows an
#: endpoint before the node that owns it (rmw names it '_NODE_NAME_UNKNOWN_' until then).
NAME_WAIT = 3.0
UNKNOWN = '_NODE_NAME_UNKNOWN_'


def _peers(infos, cannot_match) -> list:
    return sorted({f'{i.node_namespace.rstrip("/")}/{i.node_name} ({describe(i.qos_profile)})'
                   for i in infos if cannot_match(i.qos_profile)})


def _incompatible(node, endpoint: list, side: str, profile: QoSProfile):
    """The incompatible-QoS callback of one endpoint (`endpoint[0]` once created): one error
    line, once the peers' names are known (or after NAME_WAIT s)."""
    def lookup(topic):
        if side == 'subscription':
            return _peers(node.get_publishers_info_by_topic(topic),
                          lambda offered: not matches(profile, offered))
        return _peers(node.get_subscriptions_info_by_topic(topic),
                      lambda requested: not matches(requested, profile))

    def on_event(event) -> None:
        topic = endpoint[0].topic_name if endpoint else '?'
        policy = qos_policy_name_from_kind(event.last_policy_kind)
        started = time.monotonic()
        timer = []

        def report() -> None:
            peers = lookup(topic)
            if (not peers or any(UNKNOWN in p for p in peers)) and \
                    time.monotonic() - started < NAME_WAIT:
                return
            timer[0].cancel()
            node.destroy_timer(timer[0])
            names = ', '.join(peers) or "a node not in this node's graph yet"
            if side == 'subscription':
                text = (f"subscription of '{topic}' requests {describe(profile)}; publisher "
                        f'{names} cannot offer it (policy {policy}): no messages from it')
            else:
                text = (f"publisher of '{topic}' offers {describe(profile)}; subscription "
                        f'{names} asks for more (policy {policy}): no messages to it')
            node.get_logger().error(f'incompatible QoS: {text}')
        timer.append(node.create_timer(0.1, report, clock=Clock(clock_type=ClockType.STEADY_TIME)))
    return on_event


def publisher(node, msg_type, topic: str, profile: QoSProfile):
    """`node.create_publisher` with the incompatible-QoS event logged (module doc)."""
    endpoint = []
    events = PublisherEventCallbacks(
        incompatible_qos=_incompatible(node, endpoint, 'publisher', profile))
    endpoint.append(node.create_publisher(msg_type, topic, profile, event_callbacks=events))
    return endpoint[0]


def subscription(node, msg_type, topic: str, callback, profile: QoSProfile, **kwargs):
    """`node.create_subscription` with the incompatible-QoS event logged (module doc)."""
    endpoint = []
    events = SubscriptionEventCallbacks(
        incompatible_qos=_incompatible(node, endpoint, 'subscription', profile))
    endpoint.append(node.create_subscription(msg_type, topic, callback, profile,
                                             event_callbacks=events, **kwargs))
    return endpoint[0]
