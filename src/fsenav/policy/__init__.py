"""Global goal selectors: who picks the long-term goal every global step (paper III.D).

Each selector implements :class:`~fsenav.policy.base.GoalSelector`; :data:`SELECTORS` maps
the ``--method`` names of the map-based baselines to their classes.
"""
