tactician: {bounce_subgoal: false}
