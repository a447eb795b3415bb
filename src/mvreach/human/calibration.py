"""The old path of :mod:`mvreach.evaluation.calibration`; it forwards the names (:mod:`mvreach.human._moved`)."""

from mvreach.human._moved import forward

__getattr__ = forward("mvreach.evaluation.calibration")
