"""The old path of :mod:`mvreach.evaluation.validation_report`; it forwards the names (:mod:`mvreach.human._moved`)."""

from mvreach.human._moved import forward

__getattr__ = forward("mvreach.evaluation.validation_report")
