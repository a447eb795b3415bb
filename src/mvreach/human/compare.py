"""The old path of :mod:`mvreach.evaluation.trial_measures`; it forwards the names (:mod:`mvreach.human._moved`)."""

from mvreach.human._moved import forward

__getattr__ = forward("mvreach.evaluation.trial_measures")
