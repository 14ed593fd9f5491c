# Table 3 extended: the tactician judge's initial overrule probability j0 against rho, phi 0.95.
# aj sweep ros2_ws/src/aj_bringup/config/sweeps/j0_rho.yaml --out runs/sweep_j0_rho
#   (--reuse runs/heldout-all copies its four paper-row points from `aj experiment all --seed 101`)
name: j0_rho
preset: shrl
episodes: 150
seed: 101
seeds: 10
judge_row: 1
axes:
  judge.tactician.j0: [0.05, 0.25, 0.5, 0.75, 0.95, 1.0]
  judge.tactician.rho: [1.1, 1.5, 2.0, 4.0, 8.0, 16.0]
