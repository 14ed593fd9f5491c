# aj tune hrl: what the paper leaves open for the hierarchy (the tactician's and strategist's
# tables, what a strategy's last update bootstraps on, the strategy frame, the subgoal test, the
# step cap, the subgoal pseudo-reward, the strategist's state). Table 1 fixes epsilon 0.05, the rewards and the dynamics. The recharge
# landmark is left out: it tells the strategist where it is, which flat SARSA is never told
# (docs/learning.md); so is the strategist's gamma, which the root must share. Each list is a
# set of choices; the defaults are always tried first.
axes:
  agent.tactician.end_value: [strategist, none]
  agent.tactician.q_init: [-100.0, -30.0, 0.0]
  agent.tactician.alpha: [0.2, 0.3]
  agent.tactician.gamma: [0.95, 0.98, 0.99]
  agent.tactician.frame: [strategy, world]
  agent.tactician.stationary_along: [true, false]
  agent.tactician.step_cap: [20, 30, 40, 60]
  agent.tactician.subgoal_reward: [0.0, 10.0, 20.0]
  agent.strategist.q_init: [-100.0, -30.0, 0.0]
  agent.strategist.alpha: [0.2, 0.3]
  agent.strategist.range_thresholds: [[1.5, 4.0, 8.0], [1.0, 2.5], [2.0, 6.0]]
  agent.strategist.history: [1, 2]
