flat: {gamma: 0.99}
