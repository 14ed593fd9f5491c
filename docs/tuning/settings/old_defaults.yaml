# The defaults before the learning family (docs/design-notes.md, "Learning").
flat: {gamma: 0.95, q_init: -20.0}
tactician: {bounce_subgoal: true}
strategist: {alpha: 0.2, q_init: 0.0}
