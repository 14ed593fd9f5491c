# aj tune flat: the best of 16 settings by the mean return of the last 30 of 150 episodes, seeds 1-5 (p0002, score -996.1)
flat:
  alpha: 0.1
  gamma: 0.995
  q_init: -100.0
  range_thresholds: [1.0, 2.5]
  velocity_magnitudes: [0.3, 1.2]
