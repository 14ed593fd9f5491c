tactician: {stationary_along: false}
