"""The old path of :mod:`mvreach.evaluation.mvreach_models`; it forwards the names (:mod:`mvreach.human._moved`)."""

from mvreach.human._moved import forward

__getattr__ = forward("mvreach.evaluation.mvreach_models")
