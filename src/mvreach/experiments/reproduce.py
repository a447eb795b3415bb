"""`mvreach reproduce`: every experiment of the paper's sections 2-4 into DIR/report.md, PNG figures and
DIR/metrics.json. Every number the report quotes is in metrics.json."""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

import mvreach.evaluation.paper_layout as layout
import mvreach.sigma as sigma
from mvreach._provenance import markdown_text, provenance
from mvreach.arms.human import HumanArm
from mvreach.core.gains import solve_gains
from mvreach.evaluation.model_comparison import run_comparison
from mvreach.experiments import fitts, gain_profiles, planar_reaches, spatial_reaches
from mvreach.sigma import SigmaRangeWarning

#: Acceptance thresholds the report checks its numbers against.
STRAIGHTNESS_LIMIT = 0.03
PEAK_RATIO_RANGE = (0.4, 0.6)
FITTS_R2_MIN = 0.95


@dataclass
class Report:
    """Markdown sections, figures and metrics collected while the experiments run."""

    out: Path
    sections: list[str] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)

    def figure(self, fig: Any, name: str, caption: str) -> None:
        fig.savefig(self.out / name, dpi=110)
        import matplotlib.pyplot as plt  # optional: the plot extra

        plt.close(fig)
        self.sections.append(f"![{caption}]({name})\n\n*{caption}*\n")

    def text(self, markdown: str) -> None:
        self.sections.append(markdown.strip() + "\n")


def _verdict(ok: bool) -> str:
    return "supports" if ok else "**contradicts**"


def _gains_section(report: Report) -> None:
    profiles = gain_profiles.figure1_profiles()
    report.figure(
        _plots().plot_gain_profiles(profiles, ["k1", "k3", "k5", "k7", "k9"], "Fig. 1: gains, c = 1, D = I"),
        "fig01_gains.png",
        "Fig. 1: k1, k3, k5, k7, k9 of eq. 20 for t_f = 1.0 s and 2.5 s, sigma = c = 1, D = I, qbar = (1, 1)",
    )
    largest = max(float(np.max(np.abs(np.stack(list(p.gains.values()))))) for p in profiles)
    residual = max(p.proposition1_residual for p in profiles)
    report.metrics["gains"] = {"largest_abs_gain": largest, "proposition1_max_relative_residual": residual}
    report.text(
        f"**Claim (section 2.2): the gains are bounded and well-behaved.** Largest |k| over both durations: "
        f"{largest:.3g}; Proposition 1's invariant k1 k3 - k9^2/4 = d1 d3 exp(-(t_f - t)/c) holds to "
        f"{residual:.1e} relative: {_verdict(np.isfinite(largest) and residual < 1e-8)} the claim."
    )


def _sigma_section(report: Report) -> None:
    from mvreach.plotting import sigma as sigma_plots  # optional: the plot extra (matplotlib)

    table = sigma.shipped_table()
    report.figure(
        sigma_plots.plot_sigma_table(table),
        "fig03_sigma_table.png",
        "Fig. 3: fitted variance scale factors (black sigma_1, gray sigma_2) against heading, per q2(0)",
    )


def _planar_section(report: Report) -> list[planar_reaches.PlanarReach]:
    reaches = planar_reaches.five_movements()
    report.figure(
        _plots().plot_reaches(reaches, planar_reaches.VARIANTS, "Figs. 6 and 8: planar reaches"),
        "fig06_planar_reaches.png",
        "Figs. 6 and 8: hand paths and speeds of T2->T5, T5->T3, T3->T1, T1->T4, T4->T5 "
        f"(auto sigma; paper aim; one shared sigma = {planar_reaches.SHARED_SIGMA})",
    )
    table = ["| movement | variant | sigma | max dev / chord | J_traj [cm^2] | t_peak / t_f | peak / mean |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    per_movement: dict[str, dict[str, Any]] = {}
    for record in reaches:
        m = record.metrics
        per_movement.setdefault(record.name, {})[record.variant] = {
            **m.as_dict(),
            "sigma": record.motion.sigma.tolist(),
        }
        table.append(
            f"| {record.name} | {record.variant} | {np.round(record.motion.sigma, 3).tolist()} | "
            f"{m.max_deviation_ratio:.4f} | {m.path_area * 1e4:.3f} | {m.peak_time_ratio:.3f} | "
            f"{m.peak_to_mean_speed:.3f} |"
        )
    auto = [r.metrics for r in reaches if r.variant == "auto"]
    median_deviation = float(np.median([m.max_deviation_ratio for m in auto]))
    peaks = [m.peak_time_ratio for m in auto]
    peaks_ok = all(PEAK_RATIO_RANGE[0] <= p <= PEAK_RATIO_RANGE[1] for p in peaks)
    shared = float(np.median([r.metrics.max_deviation_ratio for r in reaches if r.variant == "shared"]))
    report.metrics["planar"] = {
        "movements": per_movement,
        "auto_median_max_deviation_ratio": median_deviation,
        "shared_median_max_deviation_ratio": shared,
        "auto_peak_time_ratios": peaks,
    }
    report.text("\n".join(table))
    alternative = planar_reaches.five_movements(targets=layout.ALTERNATIVE_TARGETS, variants=("auto",))
    alternative_deviations = {r.name: r.metrics.max_deviation_ratio for r in alternative}
    alternative_median = float(np.median(list(alternative_deviations.values())))
    report.metrics["planar"]["alternative_layout"] = {
        "auto_max_deviation_ratio": alternative_deviations,
        "auto_median_max_deviation_ratio": alternative_median,
    }
    report.text(
        f"**Claim (section 4.1): nearly straight hand paths.** Median max deviation / chord with sigma='auto': "
        f"{median_deviation:.4f} (threshold {STRAIGHTNESS_LIMIT}; one shared sigma: {shared:.4f}): "
        f"{_verdict(median_deviation <= STRAIGHTNESS_LIMIT)} the claim for this layout. Movements that need one "
        "joint almost alone stay curved (T3->T1 and T4->T5 here): the law moves each joint monotonically, so "
        "no sigma can straighten an arc about one joint. On the alternative layout (targets on arcs about the "
        f"shoulder) the median is {alternative_median:.4f} "
        f"({', '.join(f'{k} {v:.3f}' for k, v in alternative_deviations.items())}): "
        f"{_verdict(alternative_median <= STRAIGHTNESS_LIMIT)} the claim there.\n\n"
        f"**Claim: bell-shaped speed profiles.** Time of peak hand speed / t_f (t_f = {layout.DURATION} s, the "
        f"movement phase; the settling phase follows) with sigma='auto': "
        f"{', '.join(f'{p:.3f}' for p in peaks)}; all in {list(PEAK_RATIO_RANGE)}: {_verdict(peaks_ok)} the "
        "claim. Peak / mean speed is 1.875 for minimum jerk."
    )
    return reaches


def _gains_t3_t1_section(report: Report) -> None:
    record = planar_reaches.planar_reach("T3", "T1", "auto")
    profile = gain_profiles.two_link_profile(solve_gains(record.motion.sigma, layout.DURATION, record.motion.target))
    names = [f"k{i}" for i in range(1, 11)]
    report.figure(
        _plots().plot_gain_profiles([profile], names, "Fig. 7: gains of T3->T1"),
        "fig07_gains_t3_t1.png",
        "Fig. 7: the ten gains k1..k10 of eq. 20 for T3->T1 (sigma='auto', default D, law aimed for landing)",
    )


def _fitts_section(report: Report, spatial: list[spatial_reaches.SpatialMotion]) -> None:
    arm = layout.planar_arm()
    q_start, q_goal = layout.movement_postures(arm, "T3", "T1")
    planar_sigma = sigma.planar(q_start, q_goal)
    human = HumanArm()
    motion = spatial[0]
    spatial_sigma = sigma.spatial(human, motion.start, motion.goal)
    experiments = {
        "planar T3->T1": fitts.fitts_experiment(arm, q_start, q_goal, planar_sigma),
        f"7-DOF {motion.name}": fitts.fitts_experiment(human, motion.start, motion.goal, spatial_sigma),
    }
    report.figure(
        _plots().plot_fitts(experiments, "Figs. 9 and 14(b): Fitts' law"),
        "fig09_fitts.png",
        "Figs. 9 and 14(b): movement time against log2(2A/W), W the RMS hand error at t_f from the exact moments "
        "(line) and from Monte Carlo (crosses)",
    )
    lines = []
    for key, label in (("planar", "planar T3->T1"), ("spatial", f"7-DOF {motion.name}")):
        experiment = experiments[label]
        fit = experiment.fit
        report.metrics.setdefault("fitts", {})[key] = {
            "slope": fit.slope,
            "intercept": fit.intercept,
            "r_squared": fit.r_squared,
            "monte_carlo_r_squared": experiment.monte_carlo_fit.r_squared,
            "durations": experiment.durations.tolist(),
            "widths": experiment.widths.tolist(),
        }
        lines.append(
            f"- {label}: T = {fit.intercept:.3f} + {fit.slope:.3f} log2(2A/W), R^2 = {fit.r_squared:.4f} "
            f"(Monte Carlo widths: R^2 = {experiment.monte_carlo_fit.r_squared:.3f}): "
            f"{_verdict(fit.r_squared >= FITTS_R2_MIN)} the claim (threshold {FITTS_R2_MIN})."
        )
    report.text("**Claim (sections 4.1, 4.2): the motions satisfy Fitts' law.**\n\n" + "\n".join(lines))


def _spatial_section(report: Report, motions: list[spatial_reaches.SpatialMotion]) -> None:
    reaches = [spatial_reaches.spatial_reach(motion) for motion in motions]
    report.figure(
        _plots().plot_reaches(reaches, ["auto"], "Figs. 12 and 14(a): 7-DOF reaches (x-y projection)"),
        "fig12_spatial_reaches.png",
        "Figs. 12 and 14(a): 7-DOF human-arm hand paths (projected on the horizontal plane) and speeds",
    )
    lines = []
    for record in reaches:
        m = record.metrics
        report.metrics.setdefault("spatial", {})[record.name] = {
            **m.as_dict(),
            "sigma": record.motion.sigma.tolist(),
        }
        lines.append(
            f"- {record.name}: max deviation / chord {m.max_deviation_ratio:.4f}, t_peak / t_f "
            f"{m.peak_time_ratio:.3f}, peak / mean speed {m.peak_to_mean_speed:.3f}"
        )
    deviations = [r.metrics.max_deviation_ratio for r in reaches]
    peaks = [r.metrics.peak_time_ratio for r in reaches]
    straight = max(deviations) <= STRAIGHTNESS_LIMIT
    bell = all(PEAK_RATIO_RANGE[0] <= p <= PEAK_RATIO_RANGE[1] for p in peaks)
    report.text(
        "**7-DOF arm (section 4.2)**, sigma='auto' by the paper's mapping:\n\n"
        + "\n".join(lines)
        + f"\n\n**Claim (section 4.2): straight hand paths on the 7-DOF arm.** Max deviation / chord "
        f"{', '.join(f'{d:.3f}' for d in deviations)} against the planar threshold {STRAIGHTNESS_LIMIT}: "
        f"{_verdict(straight)} the claim. The law interpolates each joint monotonically, and on a 7-DOF arm the "
        "hand then bends away from the chord; the paper compares its Fig. 12 paths with human ones, which are "
        "curved too (median 0.17 on the UE-ADL recordings, `mvreach validate-human`).\n\n"
        f"**Claim: bell-shaped speed on the 7-DOF arm.** t_peak / t_f {', '.join(f'{p:.3f}' for p in peaks)}, "
        f"all in {list(PEAK_RATIO_RANGE)}: {_verdict(bell)} the claim."
    )


def _compare_section(report: Report) -> None:
    """The centre-out table of :func:`mvreach.compare.run_comparison` (one repeat; ``compare/`` holds it all)."""
    result = run_comparison(report.out / "compare", repeats=1, progress=False)
    text = (report.out / "compare" / "compare.md").read_text(encoding="utf-8")
    centre_out = text.split("## centre_out", 1)[1].split("\n## ", 1)[0].strip()
    report.metrics["compare"] = {"losses": [loss.measure for loss in result.losses.get("centre_out", ())]}
    report.text(
        "Every model on Todorov & Li's eight centre-out reaches (medians; the paper's planar layout, the figures and "
        "every number are in `compare/`, made by `mvreach compare`). Endpoint variances are in each model's own "
        "noise scale.\n\n" + centre_out
    )


def _plots() -> Any:
    from mvreach.plotting import experiments as plots  # optional: the plot extra (matplotlib)

    return plots


def _made_by(report: Report) -> str:
    """The version, date and command of this run, as a report line (also stored in metrics.json)."""
    made = provenance()
    report.metrics["provenance"] = made
    return f"Made by mvreach {made['mvreach_version']} on {made['date']}: `{made['command']}`."


def reproduce(out: str | Path, progress: bool = True) -> dict[str, Any]:
    """Run every experiment, write ``out/report.md``, the figures and ``out/metrics.json``; return the metrics."""
    import matplotlib  # optional: the plot extra

    matplotlib.use("Agg")
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    report = Report(directory)
    report.text(
        "# mvreach: the experiments of Kim, Jang & Park (2014), redone\n\n"
        "Each claim of the paper is stated next to the number measured here; every number is also in "
        f"metrics.json.\n\n{_made_by(report)}\n\n**Planar layout.** "
        + markdown_text("\n\n".join((layout.__doc__ or "").split("\n\n")[1:]))
    )
    spatial = spatial_reaches.spatial_motions()
    steps: list[tuple[str, Callable[[], object]]] = [
        ("gain profiles (Fig. 1)", lambda: _gains_section(report)),
        ("sigma table (Fig. 3)", lambda: _sigma_section(report)),
        ("planar reaches (Figs. 6, 8)", lambda: _planar_section(report)),
        ("gains of T3->T1 (Fig. 7)", lambda: _gains_t3_t1_section(report)),
        ("7-DOF reaches (Figs. 12, 14a)", lambda: _spatial_section(report, spatial)),
        ("Fitts' law (Figs. 9, 14b)", lambda: _fitts_section(report, spatial)),
        ("mvreach beside other models", lambda: _compare_section(report)),
    ]
    notes: list[str] = []
    for label, step in tqdm(steps, desc="reproduce", disable=not progress):
        report.text(f"## {label}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", SigmaRangeWarning)
            step()
        notes += [f"- {label}: {w.message}" for w in caught if issubclass(w.category, SigmaRangeWarning)]
    if notes:
        report.text("## Notes\n\nThe sigma lookup left its fitted range here (it warns and says what it did):")
        report.text("\n".join(dict.fromkeys(notes)))
    report.metrics["sigma_range_notes"] = list(dict.fromkeys(notes))
    (directory / "report.md").write_text("\n".join(report.sections))
    (directory / "metrics.json").write_text(json.dumps(report.metrics, indent=2))
    return report.metrics
