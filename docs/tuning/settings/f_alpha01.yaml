flat: {alpha: 0.1}
