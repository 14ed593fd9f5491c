"""QoS profiles of the env node's topics, chosen on purpose and named in one place (STYLE.md).

- `COMMAND` (subscription `cmd`): reliable, keep last 10, volatile. Every command counts in
  lockstep; a short queue absorbs a burst (duplicates, a stale command) without losing the
  current one.
- `EVENT` (`step`, `episode`): reliable, keep last 100, volatile. Learners, judges and the
  recorder must see every step event; 100 covers any burst the lockstep protocol can produce.
- `LATCHED` (`world`): reliable, keep last 1, transient local: a late subscriber (a viewer, the
  recorder) still gets the markers, which are published once.
- `SENSOR` (`scan`, `velocity`, `battery`, `odom`, `recharge`): keep last 1, volatile: only the
  newest state matters (the paper's depth-1 queue). Offered *reliable* so that reliable and
  best-effort (sensor-data) subscribers both match; a reliable keep-last-1 writer still
  replaces an unsent sample by the newer one instead of blocking.
- `CLOCK` (`/clock`): reliable, keep last 1, volatile; rclpy's TimeSource subscribes it best
  effort, which a reliable publisher matches. Published at the sensor rate, not per substep.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
EVENT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                   reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SENSOR = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
