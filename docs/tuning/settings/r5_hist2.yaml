# Round 5: the strategist keys on its last two strategies (aliased wall stops told apart by
# where the UAV came from), the defaults otherwise.
tactician: {bounce_subgoal: false}
strategist: {q_init: -100.0, alpha: 0.3, history: 2}
