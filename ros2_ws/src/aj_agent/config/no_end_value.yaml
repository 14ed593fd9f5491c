# Agent settings (aj run / aj experiment --agent-config FILE): the hierarchy's defaults of rounds
# 1-6 (docs/learning.md), before its tactician valued where a strategy ends. A direction
# strategy learns within itself only, as in the paper's Algorithm 2: its last update at its
# subgoal bootstraps on nothing, at its step cap on its own table; the tables start at -30 with
# gamma 0.98. Every hierarchy result made before round 7 (the ablation, Table 3 extended, the
# readings and worlds) used these, and the hierarchy's settings files of rounds 1-6
# (docs/tuning/settings) are relative to them: to rerun one, merge it over this file.
tactician: {end_value: none, q_init: -30.0, gamma: 0.98}
