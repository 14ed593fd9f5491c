# Agent settings (aj run / aj experiment --agent-config FILE): the learners' node parameters.
# The tactician learns in the frame of its strategy and stops on the velocity toward the wall;
# every table starts pessimistic, near the value of wandering for ever (-1 / (1 - gamma)), so a
# learner keeps to what it has tried and explores with epsilon only. Measured against the
# defaults in the README's design notes ("Learning: what the tables start from and see").
flat:
  q_init: -20.0        # gamma 0.95: -1 / (1 - 0.95)
tactician:
  frame: strategy
  stationary_along: true
  q_init: -30.0
