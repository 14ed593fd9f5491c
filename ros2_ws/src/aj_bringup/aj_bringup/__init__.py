"""Graph runner, presets, MCAP recorder, bag replay, batch runner, metrics, plots and the aj command line."""
