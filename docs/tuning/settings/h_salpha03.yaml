strategist: {alpha: 0.3}
