"""The facade ``import mvreach as mr``: what ``dir(mr)`` lists, and that every listed name loads."""

from __future__ import annotations

import types

import mvreach as mr


def test_dir_lists_the_public_names_only() -> None:
    """``dir(mr)`` is ``__all__``: no module-level helper (``importlib``, ``Any``, ``TYPE_CHECKING``), no private
    name, not even after a name was loaded (loaded names land in the module's globals)."""
    mr.reach  # noqa: B018  # loaded: now in globals()
    listed = dir(mr)
    assert listed == sorted(mr.__all__)
    assert not {"importlib", "Any", "TYPE_CHECKING", "annotations"} & set(listed)
    assert [name for name in listed if name.startswith("_")] == ["__version__"]


def test_every_public_name_loads_and_reach_problem_is_public() -> None:
    for name in mr.__all__:
        value = getattr(mr, name)
        assert value is not None
        if isinstance(value, types.ModuleType):
            assert value.__name__ == f"mvreach.{name}"
    from mvreach.planning import ReachProblem

    assert mr.ReachProblem is ReachProblem
    from mvreach.planning.reach import JointLimitWarning  # the old import path keeps working

    assert JointLimitWarning is mr.JointLimitWarning
