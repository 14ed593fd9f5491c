# Agent settings (aj run / aj experiment --agent-config FILE): the tactician values where its
# strategy ends. When a direction strategy ends at its subgoal or its step cap, the last update
# of its table bootstraps on gamma times the strategist's greedy value of the state it ended in
# (as HAMQ learns a HAM's choice points), so a strategy learns to stop where the route goes on,
# not at the nearest wall. Its tables then hold returns of the strategist's scale: they start
# at -100 (the strategist's start) with gamma 0.99 (the strategist's). Chosen on tuning seeds
# 1-5 over the learning family and the calibrated world (docs/learning.md, "Round 7"). Not the
# default: it goes beyond the paper's Algorithm 2, where a strategy learns within itself only.
tactician: {end_value: strategist, q_init: -100.0, gamma: 0.99}
