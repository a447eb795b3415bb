"""The ``mvreach`` command line: plan motions, regenerate tables, reproduce the paper."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
import numpy as np

from mvreach import __version__


def parse_numbers(text: str | None, name: str) -> Any:
    """Comma- or space-separated numbers, e.g. ``"0, 1.5"``; None stays None."""
    if text is None:
        return None
    parts = [part for part in text.replace(",", " ").split() if part]
    try:
        values = np.array([float(part) for part in parts])
    except ValueError:
        message = f"expected numbers separated by commas, got {text!r}"
        raise click.BadParameter(message, param_hint=name) from None
    if values.size == 0:
        raise click.BadParameter("expected at least one number", param_hint=name)
    return values


def _scalar_or_array(values: Any) -> Any:
    """One parsed number as a float (shared by every joint), several as the array, None as None."""
    return float(values[0]) if values is not None and values.size == 1 else values


def library_errors(function: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the library's ValueError/TypeError and file errors into a one-line CLI error, not a traceback."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return function(*args, **kwargs)
        except (ValueError, TypeError, OSError) as error:
            raise click.ClickException(str(error)) from error

    wrapper.__name__ = function.__name__
    wrapper.__doc__ = function.__doc__
    return wrapper


def build_arm(lengths: str | None, arm_name: str | None, urdf: Path | None, tip: str | None) -> Any:
    """The arm chosen by --lengths, --arm or --urdf/--tip (at most one), or None."""
    chosen = [flag for flag, value in (("--lengths", lengths), ("--arm", arm_name), ("--urdf", urdf)) if value]
    if len(chosen) > 1:
        raise click.UsageError(f"choose one arm, got {' and '.join(chosen)}")
    if tip is not None and urdf is None:
        raise click.UsageError("--tip needs --urdf")
    if lengths is not None:
        from mvreach.arms import PlanarArm

        return PlanarArm(parse_numbers(lengths, "--lengths"))
    if arm_name is not None:
        from mvreach.arms import load_arm

        return load_arm(arm_name)
    if urdf is not None:
        if tip is None:
            raise click.UsageError("--urdf needs --tip FRAME, the frame of the hand point")
        from mvreach.arms import UrdfArm

        return UrdfArm(urdf, tip=tip)
    return None


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mvreach")
def main() -> None:
    """mvreach: human-like arm motions from the minimum-variance feedback law of Kim, Jang & Park (2014).

    Plan a motion with `mvreach plan`; see `mvreach COMMAND --help` for each command.
    """


@main.command()
@click.option("--start", required=True, help="Start joint angles [rad], comma-separated, e.g. '0,1.5'.")
@click.option("--goal", default=None, help="Goal joint angles [rad], comma-separated (or use --goal-hand).")
@click.option(
    "--goal-hand",
    default=None,
    help="Hand-space goal [m], 'x,y' (planar) or 'x,y,z', solved by inverse kinematics within the limits.",
)
@click.option(
    "--duration",
    type=float,
    default=None,
    help="Movement time t_f [s] [default: 0.8; with --max-* limits, the shortest within them (and the arm's)].",
)
@click.option(
    "--sigma",
    default=None,
    help="Variance scale factor(s): one number, one per joint (comma-separated), or 'auto' (needs an arm) "
    "[default: 0.2, or the preset's].",
)
@click.option(
    "--weights",
    default=None,
    help="diag(D): 2n numbers, positions first (3n with --lag: accelerations last) [default: 1 and 0.1].",
)
@click.option("--lengths", default=None, help="Link lengths [m] of a planar arm, to compute the hand path.")
@click.option(
    "--arm",
    "arm_name",
    type=click.Choice(["human", "panda", "ur5", "human_urdf"]),
    default=None,
    help="A ready-made arm: the 7-DOF HumanArm, Franka Panda, UR5 or the human model's right arm (URDF).",
)
@click.option("--urdf", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="A URDF file of any serial robot (with --tip).")  # fmt: skip
@click.option("--tip", default=None, help="Tip frame of the --urdf chain (the hand point).")
@click.option(
    "--settle", type=float, default=None, help="Settling time after t_f [s] [default: 0.3, or the preset's share]."
)
@click.option("--lag", type=float, default=None, help="Smooth onset: lag [s] between command and acceleration [0].")
@click.option(
    "--preset",
    default=None,
    help="Fitted parameters: 'human' (shipped, fitted on recorded reaches) or a preset file (mvreach fit-preset).",
)
@click.option("--max-velocity", default=None, help="Joint speed limit(s) [rad/s]: one number or one per joint.")
@click.option("--max-acceleration", default=None, help="Joint acceleration limit(s) [rad/s^2].")
@click.option("--max-jerk", default=None, help="Joint jerk limit(s) [rad/s^3] (needs --lag > 0).")
@click.option("--rate", type=float, default=1000.0, show_default=True, help="Sampling rate [Hz].")
@click.option(
    "--aim",
    type=click.Choice(["goal", "paper"]),
    default="goal",
    show_default=True,
    help="'goal' ends at rest exactly at the goal; 'paper' aims the law at the goal as the paper does.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Output file (.json, .csv or .npz). Without it, JSON goes to standard output.",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["json", "csv", "npz", "trajectory"]),
    default=None,
    help="Output format; 'trajectory' is a ROS JointTrajectory-shaped JSON [default: from the --output extension, "
    "else json].",
)
@click.option(
    "--plot",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write a PNG of the hand path, speed profile and joint angles.",
)
@library_errors
def plan(
    start: str,
    goal: str | None,
    goal_hand: str | None,
    duration: float | None,
    sigma: str | None,
    weights: str | None,
    lengths: str | None,
    arm_name: str | None,
    urdf: Path | None,
    tip: str | None,
    settle: float | None,
    lag: float | None,
    preset: str | None,
    max_velocity: str | None,
    max_acceleration: str | None,
    max_jerk: str | None,
    rate: float,
    aim: str,
    output: Path | None,
    fmt: str | None,
    plot: Path | None,
) -> None:
    """Plan one natural motion from START to GOAL and write it as JSON, CSV or NPZ.

    The arm is a planar chain (--lengths), a ready-made arm (--arm) or a URDF chain (--urdf FILE --tip FRAME);
    without one, only joint trajectories are planned.

    \b
    Examples:
      mvreach plan --start 0,1.5 --goal 0.4,1.0 --duration 0.8 --lengths 0.35,0.35 -o m.csv --plot m.png
      mvreach plan --arm panda --start 0,-0.5,0,-2,0,1.6,0.8 --goal-hand 0.5,0.2,0.4 --duration 1 -o m.json
      mvreach plan --arm panda --start 0,-0.5,0,-2,0,1.6,0.8 --goal 0.3,0,0,-1.5,0,1.8,0.8 --lag 0.05 \
          --max-acceleration 10 --max-jerk 200 -o fastest.csv      (the shortest duration within the limits)
      mvreach plan --arm human --start 0,-1,0,1.5,0,0,0 --goal 0.3,0,0,0.5,0,0,0 --duration 0.8 --preset human
    """
    import json

    from mvreach.export import to_dict, write_motion
    from mvreach.rollout import reach

    arm = build_arm(lengths, arm_name, urdf, tip)
    if (goal is None) == (goal_hand is None):
        raise click.UsageError("give exactly one of --goal (joint angles) or --goal-hand (a hand position)")
    sigma_value: Any = None
    if sigma is not None:
        sigma_value = "auto" if sigma.strip() == "auto" else parse_numbers(sigma, "--sigma")
    if not isinstance(sigma_value, str):
        sigma_value = _scalar_or_array(sigma_value)
    limits = {
        "max_velocity": _scalar_or_array(parse_numbers(max_velocity, "--max-velocity")),
        "max_acceleration": _scalar_or_array(parse_numbers(max_acceleration, "--max-acceleration")),
        "max_jerk": _scalar_or_array(parse_numbers(max_jerk, "--max-jerk")),
    }
    if duration is None and all(value is None for value in limits.values()):
        duration = 0.8
    motion = reach(
        parse_numbers(start, "--start"),
        parse_numbers(goal, "--goal"),
        duration,
        goal_hand=parse_numbers(goal_hand, "--goal-hand"),
        sigma=sigma_value,
        weights=parse_numbers(weights, "--weights"),
        arm=arm,
        settle=settle,
        lag=lag,
        preset=preset,
        rate=rate,
        aim=aim,
        **limits,
    )
    if output is None:
        if fmt not in (None, "json"):
            raise click.UsageError("--format csv/npz needs --output FILE")
        click.echo(json.dumps(to_dict(motion)))
    else:
        write_motion(motion, output, fmt or (output.suffix.lstrip(".") or "json"))
        click.echo(f"wrote {output} ({motion.t.shape[0]} samples, {motion.n_joints} joints)", err=True)
    if plot is not None:
        from mvreach.plotting.motion import plot_motion

        figure = plot_motion(motion, title=f"mvreach plan: {motion.duration:g} s + {motion.settle:g} s settling")
        figure.savefig(plot, dpi=120)
        click.echo(f"wrote {plot}", err=True)


@main.command("sigma-table")
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Where to write the table (JSON) [default: the table shipped inside the package].",
)
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the polar plot of Fig. 3 as PNG.")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors
def sigma_table(output: Path | None, plot: Path | None, quiet: bool) -> None:
    """Regenerate the variance-scale-factor table of the paper's Fig. 3 (section 2.4).

    Two-link arm, L1 = L2 = 0.35 m, q2(0) from 0.6 to 2.6 rad, goals every 5 degrees on a 0.5 rad circle,
    t_f = 0.8 s, sigma in (0, 0.5], minimizing J = w1 J_traj + w2 J_vel. See mvreach.sigma_fit for the
    choices the paper leaves open. Takes well under 2 minutes on 2 cores.
    """
    from mvreach.sigma_fit import SHIPPED_TABLE_PATH, regenerate_table

    table = regenerate_table(output, progress=not quiet)
    click.echo(f"wrote {output or SHIPPED_TABLE_PATH}", err=True)
    if plot is not None:
        from mvreach.plotting.sigma import plot_sigma_table

        plot_sigma_table(table).savefig(plot, dpi=110)
        click.echo(f"wrote {plot}", err=True)


@main.command()
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("report"),
    show_default=True,
    help="Directory for report.md, the PNG figures and metrics.json.",
)
@click.option(
    "--refit", is_flag=True, help="Regenerate the sigma table first (about a minute) instead of the shipped one."
)
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors
def reproduce(out: Path, refit: bool, quiet: bool) -> None:
    """Redo every experiment of the paper (sections 2-4) into OUT/report.md with figures and metrics.json.

    Gain profiles (Fig. 1), the sigma table (Fig. 3), planar reaches (Figs. 6-8), Fitts' law (Figs. 9, 14b)
    and 7-DOF reaches (Figs. 12, 14a), each claim of the paper next to the number measured here.
    """
    from mvreach.experiments.reproduce import reproduce as run

    if refit:
        from mvreach import sigma
        from mvreach.sigma_fit import regenerate_table

        out.mkdir(parents=True, exist_ok=True)
        regenerate_table(out / "sigma_table.json", progress=not quiet)
        sigma.use_table(out / "sigma_table.json")
    run(out, progress=not quiet)
    click.echo(f"wrote {out / 'report.md'} and {out / 'metrics.json'}", err=True)


@main.command("validate-human")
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
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors
def validate_human(
    data_dir: Path,
    out_dir: Path,
    sigma: str,
    preset: str,
    preset_folds: int | None,
    fit_evaluations: int | None,
    no_calibrate: bool,
    no_figures: bool,
    limit: int | None,
    quiet: bool,
) -> None:
    """Compare mvreach with recorded human reaches and with minimum jerk (paper section 4.2).

    DATA_DIR has the UE-ADL layout (participants.csv, raw/, angles/, static/); trials are discovered from the
    file names, so any folder of that layout works. Writes OUT/summary.json (per-trial metrics and the
    medians per model under "aggregate"), OUT/report.md and figures. Models: mvreach (sigma auto), the
    minimum-jerk baselines, mvreach_human (the preset), mvreach_human_cv (the preset fitted on other
    participants) and mvreach_calibrated.
    """
    import json

    from mvreach.human.validate import DEFAULT_PRESET_FOLDS, run_validation

    if preset_folds == 1:
        raise click.BadParameter("use 0 (no cross-validation) or at least 2 folds", param_hint="--preset-folds")
    sigma_value: float | str = "auto" if sigma.strip() == "auto" else float(parse_numbers(sigma, "--sigma")[0])
    summary = run_validation(
        data_dir,
        out_dir,
        progress=not quiet,
        sigma=sigma_value,
        calibrated=not no_calibrate,
        figures=not no_figures,
        limit=limit,
        preset=None if preset.strip().lower() == "none" else preset,
        preset_folds=DEFAULT_PRESET_FOLDS if preset_folds is None else preset_folds,
        fit_evaluations=fit_evaluations,
    )
    click.echo(json.dumps(summary["aggregate"], indent=1))
    click.echo(f"wrote {out_dir / 'summary.json'} and {out_dir / 'report.md'}", err=True)


@main.command("fit-preset")
@click.argument("data_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Preset JSON file to write (e.g. preset.json).")  # fmt: skip
@click.option("--participants", default=None,
              help="Comma-separated participant ids to fit on, e.g. 'ADL001,ADL002' [default: all].")  # fmt: skip
@click.option("--evaluations", type=click.IntRange(min=20), default=None,
              help="Objective evaluations of the search [default: 500, about a minute on 160 trials].")  # fmt: skip
@click.option("--fix", "fixed", multiple=True, metavar="NAME=VALUE",
              help="Hold a parameter at a value, e.g. --fix lag=0 (repeatable).")  # fmt: skip
@click.option("--quiet", is_flag=True, help="No progress bar.")
@library_errors
def fit_preset(
    data_dir: Path,
    out_path: Path,
    participants: str | None,
    evaluations: int | None,
    fixed: tuple[str, ...],
    quiet: bool,
) -> None:
    """Fit every preset parameter to the recorded reaches of DATA_DIR and write the preset file.

    The objective weighs joint RMSE, speed R^2, peak-time error and hand path RMSE, each relative to minimum
    jerk on the same trials (mvreach.human.fit). The file records its provenance (participants, this command,
    package version, objective, date). Use it with `mvreach validate-human DIR --preset FILE`.
    """
    from dataclasses import replace

    from tqdm import tqdm

    from mvreach.human.dataset import open_dataset
    from mvreach.human.fit import DEFAULT_EVALUATIONS
    from mvreach.human.fit import fit_preset as run_fit

    held: dict[str, float] = {}
    for item in fixed:
        name, _, value = item.partition("=")
        if not name.strip() or not value.strip():
            raise click.BadParameter(f"expected NAME=VALUE, e.g. lag=0, got {item!r}", param_hint="--fix")
        held[name.strip()] = float(parse_numbers(value, "--fix")[0])
    dataset = open_dataset(data_dir)
    available = sorted({trial.participant for trial in dataset.trials})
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
    for trial_id in tqdm([t for t in dataset.trials if t.participant in chosen], desc="load", disable=quiet):
        try:
            trials.append(dataset.load(trial_id))
        except (ValueError, FileNotFoundError) as error:
            skipped.append(f"{trial_id.name}: {error}")
    command = f"mvreach fit-preset {data_dir} --out {out_path}"
    command += f" --participants {','.join(chosen)}" if participants is not None else ""
    command += f" --evaluations {evaluations}" if evaluations is not None else ""
    command += "".join(f" --fix {item}" for item in fixed)
    result = run_fit(trials, evaluations or DEFAULT_EVALUATIONS, fixed=held, progress=not quiet, command=command)
    preset = result.preset
    if skipped:
        preset = replace(preset, provenance={**preset.provenance, "skipped": skipped})
    preset.save(out_path)
    click.echo(preset.to_json())
    click.echo(
        f"wrote {out_path}: objective {result.start_objective:.4f} -> {result.objective:.4f} in "
        f"{result.evaluations} evaluations, {result.runtime_s:.0f} s ({len(trials)} trials)",
        err=True,
    )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
