# A few minutes on a laptop: a grid axis (phi) times 4 Latin-hypercube samples of the lower
# bound (log scale) and the tactician's learning rate, 2 seeds, on the small hall world.
# aj sweep ros2_ws/src/aj_bringup/config/sweeps/small_lhs.yaml --out runs/sweep_small
name: small_lhs
preset: shrl
world: hall
episodes: 3
max_steps: 200
seed: 1
seeds: 2
axes:
  judge.tactician.phi: [0.5, 0.95]
  judge.tactician.lower_bound: {log_uniform: [1.0e-4, 1.0e-2]}
  agent.tactician.alpha: {uniform: [0.05, 0.5]}
sampling: {method: lhs, samples: 4, seed: 7}
