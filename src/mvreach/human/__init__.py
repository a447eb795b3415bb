"""The UE-ADL recordings (motion capture of human reaches): reading them, finding movement onset, and fitting a
preset to them.

:mod:`~mvreach.human.layouts` knows the two folder layouts, :mod:`~mvreach.human.readers` reads the files,
:mod:`~mvreach.human.recordings` assembles trials (:func:`~mvreach.human.recordings.open_recordings`),
:mod:`~mvreach.human.onset` finds movement onset and offset, :mod:`~mvreach.human.usable` says which trials are
reaches, :mod:`~mvreach.human.minimum_jerk` gives the minimum-jerk motions, and :mod:`~mvreach.human.fit` (with
:mod:`~mvreach.human.fit_measures`) fits a :class:`~mvreach.Preset` to trials. The comparison of models with the
recordings (``mvreach validate-human``) is :mod:`mvreach.evaluation.validation`.
"""
