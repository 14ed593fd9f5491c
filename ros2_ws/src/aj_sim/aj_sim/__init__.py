"""Simulated UAV in a building interior: world, dynamics, sensors, battery, rewards, env node."""
