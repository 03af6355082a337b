"""The closed loop that produces episodes: the MuJoCo simulator, the world models, the planner, scenarios."""
