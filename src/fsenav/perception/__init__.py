"""Perception: RGB-D frames -> per-category scores, behind one interface.

:class:`~fsenav.perception.segmenter.Segmenter` is the interface the agent calls;
:func:`~fsenav.perception.segmenter.load_segmenter` picks an implementation by name
(``gt``, ``learned``, a checkpoint path, or ``module:callable``). The network lives in
:mod:`~fsenav.perception.rednet`, its data in :mod:`~fsenav.perception.seg_dataset` and its
training and evaluation in :mod:`~fsenav.perception.seg_train`.
"""

from fsenav.perception.segmenter import (
    DEFAULT_CHECKPOINT,
    DepthFormat,
    GroundTruthSegmenter,
    LearnedSegmenter,
    Segmenter,
    load_segmenter,
)

__all__ = [
    "DEFAULT_CHECKPOINT",
    "DepthFormat",
    "GroundTruthSegmenter",
    "LearnedSegmenter",
    "Segmenter",
    "load_segmenter",
]
