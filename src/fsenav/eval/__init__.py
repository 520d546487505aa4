"""Evaluation: Habitat's ObjectNav metrics (pure functions), the episode runner, reports."""
