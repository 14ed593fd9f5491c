tactician: {frame: world}
