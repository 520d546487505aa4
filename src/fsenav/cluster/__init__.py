"""Runs spread over a Ray cluster: the session they work in (:mod:`fsenav.cluster.session`).

Ray itself is imported only by the modules that use it (this package's, and
:mod:`fsenav.eval.ray_runner`, :mod:`fsenav.rl.ray_vec_env`), which the command line imports
only for ``--ray``.
"""
