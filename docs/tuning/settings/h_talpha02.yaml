tactician: {alpha: 0.2}
