strategist: {range_thresholds: [1.0, 2.5]}
