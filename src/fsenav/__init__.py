"""fsenav: Frontier Semantic Exploration for visual target navigation.

An ObjectNav agent after Yu, Kasaei and Cao (ICRA 2023) with its own embedded,
Habitat-compatible simulator, so the whole system runs on a plain CPU machine.
"""

__version__ = "0.1.0"
