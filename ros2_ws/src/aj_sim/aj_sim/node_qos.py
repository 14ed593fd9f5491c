"""QoS profiles of the graph's topics, chosen on purpose and named in one place (STYLE.md).

Node configuration, not core: it imports rclpy, which the cores of aj_sim (world, dynamics,
sensors, env, ...) never do; only the nodes and aj_bringup's recorder and replay import it.

- `COMMAND` (`cmd`, every `<level>/proposed`, `<level>/verdict`, `strategy`, `root_option`) and
  `EVENT` (`step`, `episode`, `<level>/status`): reliable, keep last 1000, *transient local*.
  Every decision message counts in lockstep, and DDS discovery between two processes can take
  seconds: a subscriber that matches late (a judge, the runner, the recorder) is still handed
  the messages it missed, so no first tick is ever lost. Consumers key everything by
  (episode, tick) and drop repeats, so history received on a late match is harmless. The
  depth is the writer's history: a reliable keep-last writer drops a sample that a slow reader
  (the recorder, under load) has not acknowledged once newer ones push it out, so it is deep.
- `LATCHED` (`world`): reliable, keep last 1, transient local: a late subscriber (a viewer, the
  recorder) still gets the markers, which are published once.
- `SENSOR` (subscribers of `scan`, `velocity`, `battery`, `odom`, `recharge` in realtime mode):
  reliable, keep last 1, volatile: only the newest state matters (the paper's depth-1 queue).
- `SENSOR_PUB` (the env's publishers of those topics): reliable, keep last 10, volatile.
  Reliable so that reliable and best-effort (sensor-data) subscribers both match; a keep-last
  writer never blocks. Depth 10, not 1: the last tick of an episode and tick 0 of the next
  share a stamp and are published back to back, and a lockstep reader must get both; each
  reader still keeps only its own depth (1 for `SENSOR`).
- `CLOCK` (`/clock`): reliable, keep last 1, volatile; rclpy's TimeSource subscribes it best
  effort, which a reliable publisher matches. Published at the sensor rate, not per substep.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DECISION = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND = DECISION
EVENT = DECISION
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SENSOR = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
SENSOR_PUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
