"""Random, flat SARSA and HAM hierarchy (root, strategist, tactician) actors; their nodes."""
