"""The words and records every actor-judge package shares: directions and levels
(`directions`), seeded generators (`seeding`), float32 rounding (`float32`) and the records that
cross packages (`records`: Observation, StepInfo, Proposal, Verdict). Plain Python and numpy:
no rclpy, no messages, nothing that computes a result."""
