"""The graph supervisor, batch runner, experiments, sweeps, backends, benchmarks, presets and the aj command line."""
