"""What crosses the process's boundary: atomic file writes shared by every module that writes
results, and the Ray session of runs spread over a cluster (:mod:`fsenav.io.cluster`)."""
