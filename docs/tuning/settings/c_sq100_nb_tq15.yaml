tactician: {q_init: -15.0, bounce_subgoal: false}
strategist: {q_init: -100.0}
