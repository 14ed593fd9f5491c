# Table 3 extended: the tactician judge's forgiveness phi against its punishment rho, j0 0.95
# (Table 3 row 1 elsewhere), 10 seeds a point (the held-out seeds 101-110), in the default world (calibrated, docs/worlds.md).
# aj sweep ros2_ws/src/aj_bringup/config/sweeps/phi_rho.yaml --out runs/sweep_phi_rho
#   (--reuse runs/heldout-all copies its seven paper-row points from `aj experiment all --seed 101`)
name: phi_rho
preset: shrl
episodes: 150
seed: 101
seeds: 10
judge_row: 1
axes:
  judge.tactician.phi: [0.05, 0.25, 0.45, 0.7, 0.95, 0.99]
  judge.tactician.rho: [1.1, 1.5, 2.0, 4.0, 8.0, 16.0]
