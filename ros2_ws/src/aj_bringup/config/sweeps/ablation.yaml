# The ablation of issue 17: from today's defaults, each open choice the paper leaves to us set
# back alone to its most literal reading (ros2_ws/src/aj_agent/config/paper_literal.yaml; a
# subgoal pseudo-reward of 0 and no option initiation sets, which the paper does not have; a
# strategy that learns within itself only, as in its Algorithm 2), one point each, on held-out
# seeds 101-110 in the default world (calibrated). The hierarchy's
# choices run with and without the tactician judge (hrl, shrl), flat SARSA's alone. The first
# three points are today's defaults, the study's baseline.
# aj sweep ros2_ws/src/aj_bringup/config/sweeps/ablation.yaml --out runs/ablation
#   (--reuse runs/heldout-all copies its three baseline points from `aj experiment all --seed 101`)
name: ablation
preset: shrl
episodes: 150
seed: 101
seeds: 10
judge_row: 1
points:
  - {name: defaults, preset: flat}
  - {name: defaults, preset: hrl}
  - {name: defaults, preset: shrl}
  - {name: flat_q_init_0, preset: flat, agent.flat.q_init: 0.0}
  - {name: flat_gamma_0.95, preset: flat, agent.flat.gamma: 0.95}
  - {name: end_value_none, preset: hrl, agent.tactician.end_value: none}
  - {name: end_value_none, preset: shrl, agent.tactician.end_value: none}
  - {name: world_frame, preset: hrl, agent.tactician.frame: world}
  - {name: world_frame, preset: shrl, agent.tactician.frame: world}
  - {name: full_stop, preset: hrl, agent.tactician.stationary_along: false}
  - {name: full_stop, preset: shrl, agent.tactician.stationary_along: false}
  - {name: bounce_subgoal, preset: hrl, agent.tactician.bounce_subgoal: true}
  - {name: bounce_subgoal, preset: shrl, agent.tactician.bounce_subgoal: true}
  - {name: tactician_q_init_0, preset: hrl, agent.tactician.q_init: 0.0}
  - {name: tactician_q_init_0, preset: shrl, agent.tactician.q_init: 0.0}
  - {name: strategist_q_init_0, preset: hrl, agent.strategist.q_init: 0.0}
  - {name: strategist_q_init_0, preset: shrl, agent.strategist.q_init: 0.0}
  - {name: strategist_alpha_0.2, preset: hrl, agent.strategist.alpha: 0.2}
  - {name: strategist_alpha_0.2, preset: shrl, agent.strategist.alpha: 0.2}
  - {name: no_subgoal_reward, preset: hrl, agent.tactician.subgoal_reward: 0.0}
  - {name: no_subgoal_reward, preset: shrl, agent.tactician.subgoal_reward: 0.0}
  - {name: no_initiation_sets, preset: hrl, agent.strategist.mask_satisfied: false}
  - {name: no_initiation_sets, preset: shrl, agent.strategist.mask_satisfied: false}
