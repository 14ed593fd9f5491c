strategist: {alpha: 0.1}
