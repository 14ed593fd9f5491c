# aj tune flat: what the paper leaves open for flat SARSA (Table 1 fixes epsilon 0.05, the
# rewards and the dynamics; Section IV three range levels, Critical, Close and Far, so only their
# edges are searched). Each list is a set of choices; the defaults are always tried first.
axes:
  agent.flat.q_init: [-100.0, -30.0, 0.0]
  agent.flat.alpha: [0.1, 0.2, 0.3, 0.5]
  agent.flat.gamma: [0.95, 0.98, 0.99, 0.995]
  agent.flat.range_thresholds: [[1.0, 2.5], [0.75, 2.0], [1.5, 3.5]]
  agent.flat.velocity_magnitudes: [[0.3, 0.9], [0.3, 1.2], [0.5, 1.5]]
