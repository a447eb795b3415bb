"""``mvreach validate-human`` and ``mvreach fit-preset``: the model against recorded human reaches."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import click
from tqdm import tqdm

from mvreach.cli.errors import CommandError, library_errors
from mvreach.cli.options import check_output_file, check_output_folder, one_number
from mvreach.cli.preflight import Need, check_extras, optional_extra, ue_adl_need
from mvreach.planning.preset import load_preset


@click.command("validate-human")
@click.argument("data_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Directory for summary.json, report.md and the figures.")  # fmt: skip
@click.option("--sigma", default="auto", show_default=True, help="Variance scale factor of the models, or 'auto'.")
@click.option(
    "--preset",
    default="human",
    show_default=True,
    help="The mvreach_human model: a shipped preset name or a preset JSON file (from `mvreach fit-preset`), "
    "applied untouched; 'none' leaves it out.",
)
@click.option(
    "--preset-folds",
    type=click.IntRange(min=0),
    default=None,
    help="Participant folds of mvreach_human_cv (the preset refitted on the other folds); 0 leaves it out "
    "[default: 4; fewer participants than folds leave it out with a note].",
)
@click.option("--fit-evaluations", type=click.IntRange(min=20), default=None,
              help="Objective evaluations of each fold's preset fit [default: as fit-preset].")  # fmt: skip
@click.option("--no-calibrate", is_flag=True, help="Skip the participant-split calibration model.")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
@click.option("--limit", type=click.IntRange(min=1), default=None, help="Use only the first N trials (a quick look).")
@click.option("--from-hand", is_flag=True,
              help="Give every model only the start posture, the hand target (FK of the recorded end posture) and "
              "the time: each chooses its own end posture (no figures, no calibration, no --sigma).")  # fmt: skip
@click.option("--natural-duration", is_flag=True,
              help="With --from-hand: plan at the natural duration instead of the recorded time.")  # fmt: skip
@click.option("--with-orientation", is_flag=True,
              help="With --from-hand: give the models the recorded end orientation of the hand too.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors("validate-human")
def validate_human_command(
    data_dir: Path,
    out_dir: Path,
    sigma: str,
    preset: str,
    preset_folds: int | None,
    fit_evaluations: int | None,
    no_calibrate: bool,
    no_figures: bool,
    limit: int | None,
    from_hand: bool,
    natural_duration: bool,
    with_orientation: bool,
    quiet: bool,
) -> None:
    """Compare mvreach with recorded human reaches and with minimum jerk (paper section 4.2).

    DATA_DIR is the UE-ADL dataset in either layout, told apart by its files: the published one (a plain clone
    of github.com/MiaH-kin/UE_ADLdatabase: one folder per participant with the raw and angle CSVs and the static
    trials, and the participants sheet ADLinfo.xlsx, read with openpyxl, the 'human' extra) or the compressed one
    (participants.csv, raw/, angles/, static/). Trials are discovered from the file names, so any folder of
    either layout works. Writes OUT/summary.json (per-trial metrics and the
    medians per model under "aggregate"), OUT/report.md and figures. Models: mvreach (sigma auto), the
    minimum-jerk baselines, mvreach_human (the preset), mvreach_human_cv (the preset fitted on other
    participants) and mvreach_calibrated.

    With --from-hand every model gets what a user has: the start posture, the hand target, the recorded time
    (or --natural-duration) and with --with-orientation the hand's end orientation. Models: mvreach_human (the
    preset's posture model), mvreach_human_nearest (the nearest IK posture), minimum_jerk_joint (to the nearest
    IK posture), minimum_jerk_hand and mvreach_human_cv (posture model and preset fitted on other participants);
    the end posture RMSE joins the measures, and the summary counts refused trials and hands off the target.
    """
    check_extras(ue_adl_need(data_dir))  # before the imports, which take seconds
    figures = not no_figures and optional_extra(Need("plot", "the PNG figures"))
    from mvreach.evaluation.validation import run_validation  # optional: the human extra, checked first
    from mvreach.evaluation.validation_report import summary_table  # optional: the human extra, checked first
    from mvreach.evaluation.validation_summary import DEFAULT_PRESET_FOLDS  # optional: the human extra, as above

    if preset_folds == 1:
        raise click.BadParameter("use 0 (no cross-validation) or at least 2 folds", param_hint="--preset-folds")
    for flag, given in (("--natural-duration", natural_duration), ("--with-orientation", with_orientation)):
        if given and not from_hand:
            raise click.BadParameter("only with --from-hand", param_hint=flag)
    if from_hand and preset.strip().lower() == "none":
        raise click.BadParameter("--from-hand needs a preset (its models are the preset's)", param_hint="--preset")
    sigma_value: float | str = "auto" if sigma.strip() == "auto" else one_number(sigma, "--sigma", positive=True)
    check_output_folder(out_dir, "--out")
    if from_hand:
        from mvreach.evaluation.from_hand_validation import run_from_hand_validation  # optional: the human extra
        from mvreach.evaluation.validation_summary import FROM_HAND_MEASURES  # optional: the human extra, as above

        summary = run_from_hand_validation(
            data_dir,
            out_dir,
            progress=not quiet,
            limit=limit,
            preset=preset,
            preset_folds=DEFAULT_PRESET_FOLDS if preset_folds is None else preset_folds,
            fit_evaluations=fit_evaluations,
            natural_durations=natural_duration,
            with_orientation=with_orientation,
        )
        checks = summary["from_hand"]["checks"]
        click.echo(summary_table(summary, FROM_HAND_MEASURES), nl=False)
        off = {name: n for name, n in checks["trials_off_target"].items() if n}
        click.echo(
            f"refused trials: {checks['n_trials_refused']}; hand off the target (> {checks['landing_tolerance_m']:g} "
            f"m): {', '.join(f'{name} {n}' for name, n in off.items()) or 'none'}"
        )
        if summary["from_hand"]["duration_cv"]:
            table = summary["from_hand"]["duration_cv"]
            click.echo("natural duration, median relative error on unseen participants: " + ", ".join(
                f"{name} {row['median_relative_error']:.3f}" for name, row in table.items()))  # fmt: skip
        for note in summary["notes"]:
            click.echo(f"note: {note}", err=True)
        click.echo(f"wrote {out_dir / 'summary.json'} and {out_dir / 'report.md'}", err=True)
        return
    summary = run_validation(
        data_dir,
        out_dir,
        progress=not quiet,
        sigma=sigma_value,
        calibrated=not no_calibrate,
        figures=figures,
        limit=limit,
        preset=None if preset.strip().lower() == "none" else preset,
        preset_folds=DEFAULT_PRESET_FOLDS if preset_folds is None else preset_folds,
        fit_evaluations=fit_evaluations,
    )
    click.echo(summary_table(summary), nl=False)
    if summary["skipped"]:
        click.echo(f"skipped {len(summary['skipped'])} (see summary.json), first: {summary['skipped'][0]}", err=True)
    click.echo(f"wrote {out_dir / 'summary.json'} and {out_dir / 'report.md'}", err=True)


@click.command("fit-preset")
@click.argument("data_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Preset JSON file to write (e.g. preset.json).")  # fmt: skip
@click.option("--participants", default=None,
              help="Comma-separated participant ids to fit on, e.g. 'ADL001,ADL002' [default: all].")  # fmt: skip
@click.option("--evaluations", type=click.IntRange(min=20), default=None,
              help="Objective evaluations of the search [default: 500; the time grows in proportion].")  # fmt: skip
@click.option("--fix", "fixed", multiple=True, metavar="NAME=VALUE",
              help="Hold a parameter at a value, e.g. --fix lag=0 (repeatable).")  # fmt: skip
@click.option("--only", default=None, metavar="PARTS",
              help="Comma-separated parts to fit: law (sigma, weights, lag, settling), posture (the human posture of "
                   "a hand target), duration (the natural duration); the others are kept from --base "
                   "[default: all three].")  # fmt: skip
@click.option("--base", default="human", show_default=True,
              help="The preset whose parts --only leaves out are kept: 'human' (shipped) or a file.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors("fit-preset")
def fit_preset_command(
    data_dir: Path,
    out_path: Path,
    participants: str | None,
    evaluations: int | None,
    fixed: tuple[str, ...],
    only: str | None,
    base: str,
    quiet: bool,
) -> None:
    """Fit the preset to the recorded reaches of DATA_DIR and write the preset file.

    The law's parameters: a search whose objective weighs joint RMSE, speed R^2, peak-time error and hand path
    RMSE, each relative to minimum jerk on the same trials (mvreach.human.fit), the long part. The posture model
    and the natural duration: closed-form least squares (mvreach.human.preset_models), quick and byte for byte
    again: `--only posture,duration` over the shipped preset writes the shipped file. The file records its provenance
    (participants, this command, package version, objective; the law's fit its date). Use it with
    `mvreach validate-human DIR --preset FILE`.
    """
    check_extras(ue_adl_need(data_dir))  # before the imports, which take seconds
    from mvreach.human.fit import (  # optional: the human extra, checked first
        BOUNDS,
        DEFAULT_EVALUATIONS,
        NoRunnablePreset,
        fixed_parameters,
    )
    from mvreach.human.fit import fit_preset as run_fit  # optional: the human extra, checked first
    from mvreach.human.preset_models import PRESET_MODELS, fit_preset_models  # optional: the human extra, as above
    from mvreach.human.recordings import open_recordings  # optional: the human extra, checked first
    from mvreach.human.usable import load_usable  # optional: the human extra, checked first

    held: dict[str, float] = {}
    for item in fixed:
        name, _, value = item.partition("=")
        if not name.strip() or not value.strip():
            raise click.BadParameter(f"expected NAME=VALUE, e.g. lag=0, got {item!r}", param_hint="--fix")
        if name.strip() not in BOUNDS:
            known = ", ".join(BOUNDS)
            raise click.BadParameter(f"unknown parameter {name.strip()!r}, known: {known}", param_hint="--fix")
        held[name.strip()] = one_number(value, "--fix")
    try:  # the preset's rules, before any work
        fixed_parameters(held)
    except (ValueError, TypeError) as error:
        given = " ".join(fixed)
        raise click.BadParameter(f"{given}: {str(error).removeprefix('fixed: ')}", param_hint="--fix") from None
    parts = _fit_parts(only)
    check_output_file(out_path, "--out")
    start_preset = load_preset(base, leave_out=[part for part in parts if part != "law"])  # refitted anyway
    recordings = open_recordings(data_dir)
    available = sorted({trial.participant for trial in recordings.trials})
    chosen = available
    if participants is not None:
        chosen = sorted({part.strip() for part in participants.split(",") if part.strip()})
        missing = [person for person in chosen if person not in available]
        if missing or not chosen:
            raise click.BadParameter(
                f"{', '.join(missing) or 'nothing given'}: not among the participants of {data_dir} "
                f"({', '.join(available)})",
                param_hint="--participants",
            )
    trials, skipped = [], []
    for trial_id in tqdm([t for t in recordings.trials if t.participant in chosen], desc="load", disable=quiet):
        try:
            trials.append(load_usable(recordings, trial_id))  # the rule of validate-human and compare
        except (ValueError, FileNotFoundError) as error:
            skipped.append(f"{trial_id.name}: {error}")
    command = f"mvreach fit-preset {data_dir} --out {out_path}"
    chosen_parts = f" --participants {','.join(chosen)}" if participants is not None else ""
    command += chosen_parts
    command += f" --evaluations {evaluations}" if evaluations is not None else ""
    command += "".join(f" --fix {item}" for item in fixed)
    command += f" --only {','.join(parts)}" if only is not None else ""
    command += f" --base {base}" if base != "human" else ""
    preset, summary = start_preset, f"kept the law's parameters of {base}"
    if "law" in parts:
        try:
            budget = evaluations or DEFAULT_EVALUATIONS
            result = run_fit(trials, budget, fixed=held, progress=not quiet, command=command)
        except NoRunnablePreset as error:  # its own words: reach's advice may name options this command lacks
            given = " ".join(f"--fix {item}" for item in fixed)
            raise CommandError(
                f"{given}{': ' if given else ''}{error.explanation()}; {out_path} was not written"
            ) from None
        preset = result.preset
        if skipped:
            preset = replace(preset, provenance={**preset.provenance, "skipped": skipped})
        summary = (
            f"objective {result.start_objective:.4f} -> {result.objective:.4f} in {result.evaluations} evaluations, "
            f"{result.runtime_s:.0f} s"
        )
    models = [part for part in parts if part in PRESET_MODELS]
    if models:  # their provenance without --out: the same command writes the same bytes wherever it writes them
        model_command = f"mvreach fit-preset {data_dir}{chosen_parts} --only {','.join(models)}"
        preset = fit_preset_models(trials, preset, models, command=model_command, data=str(data_dir))
    preset.save(out_path)
    click.echo(preset.to_json())
    click.echo(f"wrote {out_path}: {summary}; fitted {', '.join(parts)} ({len(trials)} trials)", err=True)
    if skipped:
        click.echo(f"skipped {len(skipped)} trial(s), not usable (see the preset's provenance): {skipped[0]}", err=True)


#: The parts of a preset that ``mvreach fit-preset --only`` names.
FIT_PARTS: tuple[str, ...] = ("law", "posture", "duration")


def _fit_parts(only: str | None) -> list[str]:
    """The parts of ``--only`` (all of :data:`FIT_PARTS` when not given), in their order."""
    if only is None:
        return list(FIT_PARTS)
    named = {part.strip() for part in only.split(",") if part.strip()}
    unknown = sorted(named - set(FIT_PARTS))
    if unknown or not named:
        raise click.BadParameter(
            f"{unknown[0] if unknown else 'nothing given'}: not a part of a preset (known: {', '.join(FIT_PARTS)})",
            param_hint="--only",
        )
    return [part for part in FIT_PARTS if part in named]
