"""The embedded ObjectNav simulator: scenes, rendering, motion, navigability, episodes, env.

Nothing here imports mapping, perception or policy code: the simulator only produces
Habitat-style observations and metrics.
"""
