# aj tune hrl: the best of 16 settings by the mean return of the last 30 of 150 episodes, seeds 1-5 (p0003, score -2416.4)
strategist:
  alpha: 0.2
  history: 2
  q_init: 0.0
  range_thresholds: [2.0, 6.0]
tactician: {alpha: 0.3, frame: strategy, gamma: 0.95, q_init: 0.0, stationary_along: true,
  step_cap: 40, subgoal_reward: 0.0}
