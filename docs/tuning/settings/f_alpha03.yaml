flat: {alpha: 0.3}
