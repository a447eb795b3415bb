"""The models of the evaluation, in table order: those of ``mvreach compare`` (:func:`default_models`: the
recorded human, mvreach's variants and the reference models minimum jerk, Ruckig, iLQG, Harris-Wolpert) and
those of ``mvreach validate-human`` (:func:`validation_laws` and :func:`validation_baselines`; the fitted
models ``mvreach_calibrated`` and ``mvreach_human_cv`` join them fold by fold, :mod:`mvreach.evaluation.validation`).
"""

from __future__ import annotations

from mvreach._extras import missing_message, missing_module
from mvreach.evaluation.harris_wolpert import HarrisWolpertModel
from mvreach.evaluation.ilqg import IlqgModel
from mvreach.evaluation.movement import Model
from mvreach.evaluation.mvreach_models import DEFAULT_SETTLE_FRACTION, LawSettings, MvreachModel, PresetLaw
from mvreach.evaluation.reference_models import (
    MinimumJerkHandModel,
    MinimumJerkJointModel,
    RecordedHumanModel,
    RuckigModel,
)
from mvreach.planning.preset import Preset

__all__ = ["default_models", "missing_default_models", "validation_baselines", "validation_laws"]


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
    if missing_module(["ruckig"]) is None:  # optional: the compare extra (run_comparison names it when missing)
        models.append(RuckigModel())
    models += [IlqgModel(), HarrisWolpertModel()]
    return tuple(models)


def missing_default_models() -> list[str]:
    """``"<model> on every movement: <why>"`` for each model :func:`default_models` leaves out because its extra is
    not installed (Ruckig without the ``compare`` extra), so that the report names it."""
    module = missing_module(["ruckig"])
    if module is None:
        return []
    return [
        f"{RuckigModel().name} on every movement: left out: {missing_message('the Ruckig model', module, 'compare')}"
    ]


def validation_laws(
    sigma: float | str = "auto", settle_fraction: float = DEFAULT_SETTLE_FRACTION, preset: Preset | None = None
) -> dict[str, Model]:
    """mvreach's models of the validation by name: ``mvreach`` (aim goal), ``mvreach_paper`` (aim paper), both with
    ``sigma`` and the settling share ``settle_fraction`` of T, and ``mvreach_human`` (``preset``) if given."""
    laws: dict[str, Model] = {
        "mvreach": LawSettings(sigma, settle_fraction=settle_fraction),
        "mvreach_paper": LawSettings(sigma, aim="paper", settle_fraction=settle_fraction, name="mvreach_paper"),
    }
    if preset is not None:
        laws["mvreach_human"] = PresetLaw(preset)
    return laws


def validation_baselines() -> tuple[Model, ...]:
    """The minimum-jerk baselines of the validation: per joint, and on the straight hand line (its hand path the
    line itself)."""
    return (MinimumJerkJointModel(), MinimumJerkHandModel(hand_path="line"))
