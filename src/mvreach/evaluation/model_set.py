"""The one set of models of the evaluation, in table order: the recorded human, mvreach's variants and the
reference models (minimum jerk, Ruckig, iLQG, Harris-Wolpert)."""

from __future__ import annotations

from mvreach.evaluation.harris_wolpert import HarrisWolpertModel
from mvreach.evaluation.ilqg import IlqgModel
from mvreach.evaluation.movement import Model
from mvreach.evaluation.mvreach_models import MvreachModel
from mvreach.evaluation.reference_models import (
    MinimumJerkHandModel,
    MinimumJerkJointModel,
    RecordedHumanModel,
    RuckigModel,
)

__all__ = ["default_models"]


def default_models(include_optional: bool = True) -> tuple[Model, ...]:
    """Every model of the comparison, in table order.

    Parameters
    ----------
    include_optional : bool
        Include Ruckig (when the ``ruckig`` package, the ``compare`` extra, is installed) and the iLQG and
        Harris-Wolpert models of the two-link arm (:mod:`mvreach.evaluation.ilqg`,
        :mod:`mvreach.evaluation.harris_wolpert`).

    Returns
    -------
    tuple of Model
    """
    models: list[Model] = [
        RecordedHumanModel(),
        MvreachModel("mvreach_paper", sigma=0.2),
        MvreachModel("mvreach_auto", sigma="auto"),
        MvreachModel("mvreach_human", sigma=None, preset="human"),
        MinimumJerkJointModel(),
        MinimumJerkHandModel(),
    ]
    if not include_optional:
        return tuple(models)
    try:
        import ruckig  # noqa: F401  # optional: the compare extra
    except ImportError:
        pass
    else:
        models.append(RuckigModel())
    models += [IlqgModel(), HarrisWolpertModel()]
    return tuple(models)
