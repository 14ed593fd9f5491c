"""Random, flat SARSA and HAM-style hierarchical (root, strategist, tactician) agents and their nodes."""
