"""Loader, onset detection and alignment for the ue-adl layout, on synthetic files and on the real set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from references.human import CLUSTER, DATA, Q_END, Q_START, RATE, make_dataset, write_vicon

from mvreach.arms.human import WINTER_LENGTH_RATIOS
from mvreach.human.onset import align, detect_movement, fill_gaps, lowpass, tangential_speed
from mvreach.human.recordings import (
    ANGLE_COLUMNS,
    discover_trials,
    load_trial,
    open_dataset,
    parse_trial_name,
    read_angles,
    read_markers,
    read_participants,
)


# ---------------------------------------------------------------- onset detection and signal conditioning
def test_detect_movement_finds_known_onset_and_offset() -> None:
    bell = np.sin(np.linspace(0.0, np.pi, 51)) ** 2  # 0 at both ends, peak 1 at sample 25
    speed = np.r_[np.zeros(30), bell, np.zeros(20)]
    window = detect_movement(speed, threshold=0.05)
    k = np.flatnonzero(bell >= 0.05)
    assert (window.onset, window.peak, window.offset) == (30 + k[0], 55, 30 + k[-1])
    assert not window.starts_in_motion and not window.ends_in_motion
    assert window.level == pytest.approx(0.05)
    assert window.movement_time(RATE) == pytest.approx((k[-1] - k[0]) / RATE)


def test_detect_movement_ignores_a_second_smaller_movement_and_flags_truncation() -> None:
    speed = np.r_[np.linspace(0.5, 1.0, 10), np.linspace(1.0, 0.0, 11), np.zeros(5), 0.3 * np.ones(5), 0.0]
    window = detect_movement(speed)
    assert window.onset == 0 and window.starts_in_motion and window.offset == 19 and not window.ends_in_motion


@pytest.mark.parametrize("bad", [np.zeros(10), np.ones(2), -np.ones(5)])
def test_detect_movement_rejects_bad_profiles(bad: np.ndarray) -> None:
    with pytest.raises(ValueError, match="speed"):
        detect_movement(bad)


def test_detect_movement_rejects_bad_threshold() -> None:
    with pytest.raises(ValueError, match="threshold"):
        detect_movement(np.r_[0.0, 1.0, 0.0], threshold=1.5)


def test_align_recovers_a_known_lag_despite_scale_and_noise() -> None:
    rng = np.random.default_rng(1)
    signal = np.r_[np.zeros(37), np.sin(np.linspace(0, np.pi, 80)) ** 3, np.zeros(50)] + 0.001 * rng.random(167)
    lag, correlation = align(0.02 * signal[37:117] + 0.001 * rng.random(80), signal)
    assert lag == 37 and correlation > 0.99


def test_lowpass_keeps_slow_and_removes_fast_components() -> None:
    t = np.arange(400) / RATE
    slow, fast = np.sin(2 * np.pi * 1.0 * t), 0.5 * np.sin(2 * np.pi * 30.0 * t)
    filtered = lowpass(slow + fast, RATE, cutoff=10.0)
    assert np.max(np.abs(filtered - slow)[50:-50]) < 0.02
    with pytest.raises(ValueError, match="Nyquist"):
        lowpass(slow, RATE, cutoff=60.0)


def test_fill_gaps_interpolates_linearly_and_reports_the_gaps() -> None:
    values = np.c_[np.arange(6.0), 2 * np.arange(6.0)]
    values[[0, 2, 3], :] = np.nan
    filled, gaps = fill_gaps(values)
    assert gaps.tolist() == [True, False, True, True, False, False]
    assert np.allclose(filled[1:], np.c_[np.arange(1.0, 6), 2 * np.arange(1.0, 6)]) and filled[0].tolist() == [1, 2]


def test_tangential_speed_of_uniform_motion() -> None:
    path = np.outer(np.arange(20) / RATE, [0.3, 0.4, 0.0])
    assert np.allclose(tangential_speed(path, RATE), 0.5)


# ---------------------------------------------------------------- readers on synthetic files
def test_synthetic_trial_round_trip(tmp_path: Path) -> None:
    root = make_dataset(tmp_path, {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1"])
    dataset = open_dataset(root)
    assert [t.name for t in dataset.trials] == ["SUB01FR1"] and dataset.notes == ()
    trial = dataset.load("SUB01FR1")
    assert trial.lag_rows == 40 and trial.alignment > 0.999
    assert trial.recorded_time == pytest.approx(0.9) and trial.q.shape == (91, 7)
    assert np.allclose(trial.q[[0, -1]], [Q_START, Q_END], atol=1e-9)
    assert (trial.upper_arm, trial.forearm) == (pytest.approx(0.32), pytest.approx(0.25))
    assert trial.hand_length == pytest.approx(0.18) and trial.hand_length_source == "static"
    # fingertip minus the cluster centroid = FK + the constant centroid offset (smooth data: filter ~ exact)
    expected = trial.arm().fk(trial.q) - CLUSTER.mean(axis=0)
    assert np.max(np.abs(trial.hand - expected)) < 1e-3
    tau = np.linspace(0.0, 1.0, 91)
    inside = np.flatnonzero(tau**2 * (1 - tau) ** 2 >= 0.05 * 0.0625)  # minimum-jerk speed >= 5 % of its peak
    assert trial.window.onset == pytest.approx(40 + inside[0], abs=1)
    assert trial.window.offset == pytest.approx(40 + inside[-1], abs=1)


def test_hand_length_falls_back_to_winter(tmp_path: Path) -> None:
    root = make_dataset(tmp_path, {"SUB01": (1.6, 300.0, 240.0)}, ["SUB01AL2"], hand=None)
    trial = open_dataset(root).load("SUB01AL2")
    assert trial.hand_length_source == "winter"
    assert trial.hand_length == pytest.approx(WINTER_LENGTH_RATIOS[2] * 1.6)
    assert trial.arm().side == "left"


def test_gaps_are_filled_and_counted(tmp_path: Path) -> None:
    root = make_dataset(tmp_path, {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1"])
    markers = read_markers(root / "raw" / "SUB01FR1.csv.xz")
    positions = dict(markers.positions)
    positions["RFTP"] = positions["RFTP"].copy()
    positions["RFTP"][60:63] = np.nan
    write_vicon(root / "raw" / "SUB01FR1.csv.xz", positions)
    assert np.isnan(read_markers(root / "raw" / "SUB01FR1.csv.xz").positions["RFTP"][61]).all()
    trial = open_dataset(root).load("SUB01FR1")
    assert trial.filled_samples == 3 and np.all(np.isfinite(trial.hand))


def test_read_markers_plain_csv_and_units(tmp_path: Path) -> None:
    path = tmp_path / "x.csv"
    write_vicon(path, {"A": np.array([[0.001, 0.002, 0.003], [np.nan, np.nan, np.nan]])}, rate=50.0)
    data = read_markers(path)
    assert data.rate == 50.0 and data.frames.tolist() == [1, 2]
    assert np.allclose(data.positions["A"][0], [0.001, 0.002, 0.003]) and np.isnan(data.positions["A"][1]).all()


def test_discover_trials_reports_unmatched_files(tmp_path: Path) -> None:
    root = make_dataset(tmp_path, {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1", "SUB01AR1"])
    (root / "angles" / "SUB01AR1angles.csv").unlink()
    (root / "angles" / "notatrialangles.csv").write_text("x\n")
    (root / "raw" / "notatrial.csv.xz").write_bytes(b"")
    trials, notes = discover_trials(root)
    assert [t.name for t in trials] == ["SUB01FR1"]
    assert any("SUB01AR1" in n and "only in raw" in n for n in notes) and any("notatrial" in n for n in notes)


def test_parse_trial_name() -> None:
    trial = parse_trial_name("ADL012AR5")
    assert (trial.participant, trial.task, trial.side, trial.repetition) == ("ADL012", "A", "R", 5)
    with pytest.raises(ValueError, match="trial name"):
        parse_trial_name("ADL012XR5")


# ---------------------------------------------------------------- malformed input
def _angles_text(header: list[str], rows: int = 5) -> str:
    return ",".join(header) + "\n" + "\n".join(",".join(["1.5"] * len(header)) for _ in range(rows)) + "\n"


def test_missing_files_raise_file_not_found(tmp_path: Path) -> None:
    for reader in (read_markers, read_angles, read_participants):
        with pytest.raises(FileNotFoundError, match="nothere.csv"):
            reader(tmp_path / "nothere.csv")
    with pytest.raises(FileNotFoundError, match="participants.csv: file not found"):
        open_dataset(tmp_path)
    make_dataset(tmp_path, {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1"])
    (tmp_path / "angles" / "SUB01FR1angles.csv").rename(tmp_path / "SUB01FR1angles.csv")
    (tmp_path / "angles").rmdir()
    with pytest.raises(FileNotFoundError, match="angles: folder not found"):
        open_dataset(tmp_path)


def test_truncated_vicon_header(tmp_path: Path) -> None:
    path = tmp_path / "short.csv"
    path.write_text("Trajectories\n100\n,,SYN:A,,\n")
    with pytest.raises(ValueError, match=r"short\.csv: truncated header"):
        read_markers(path)


@pytest.mark.parametrize(
    ("line", "text", "message"),
    [
        (0, "Nonsense", "Trajectories"),
        (1, "fast", "sampling rate"),
        (3, "Frame,X,Y", "Frame,Sub Frame"),
        (4, ",,mm,inch,mm", "unit"),
        (5, "1,0,1.0,abc,3.0", r"line 6, column 4: 'abc' is not a number"),
        (5, "1,0,1.0,2.0", "line 6 has 4 cells, expected 5"),
    ],
)
def test_malformed_vicon_files(tmp_path: Path, line: int, text: str, message: str) -> None:
    lines = [
        "Trajectories",
        "100",
        ",,SYN:A,,",
        "Frame,Sub Frame,X,Y,Z",
        ",,mm,mm,mm",
        "1,0,1.0,2.0,3.0",
        "2,0,1.0,2.0,3.0",
    ]
    lines[line] = text
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=message) as error:
        read_markers(path)
    assert "bad.csv" in str(error.value)


def test_corrupt_xz_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv.xz"
    path.write_bytes(b"not xz at all")
    with pytest.raises(ValueError, match=r"bad\.csv\.xz: cannot be read"):
        read_markers(path)


def test_angles_missing_column(tmp_path: Path) -> None:
    path = tmp_path / "Xangles.csv"
    path.write_text(_angles_text([c for c in ANGLE_COLUMNS if c != "elbow flexion-extension"]))
    with pytest.raises(ValueError, match=r"Xangles\.csv: missing column 'elbow flexion-extension'"):
        read_angles(path)


@pytest.mark.parametrize(
    ("cell", "message"), [("oops", "'oops' is not a number"), ("", "is empty"), ("nan", "not a finite number")]
)
def test_angles_bad_cell(tmp_path: Path, cell: str, message: str) -> None:
    path = tmp_path / "Xangles.csv"
    lines = _angles_text(list(ANGLE_COLUMNS)).splitlines()
    cells = lines[3].split(",")
    cells[5] = cell
    lines[3] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=f"line 4, column 6.*{message}|line 4, column 6 is empty"):
        read_angles(path)


def test_angles_empty_and_short(tmp_path: Path) -> None:
    path = tmp_path / "Xangles.csv"
    path.write_text("")
    with pytest.raises(ValueError, match="missing header"):
        read_angles(path)
    path.write_text(_angles_text(list(ANGLE_COLUMNS), rows=2))
    with pytest.raises(ValueError, match="at least 3 rows"):
        read_angles(path)


def test_participants_malformed(tmp_path: Path) -> None:
    path = tmp_path / "participants.csv"
    path.write_text("Participant,Height ,LUA,LLA,RUA\nP1,1.7,300,250,300\n")
    with pytest.raises(ValueError, match="missing column 'RLA'"):
        read_participants(path)
    path.write_text("Participant,Height ,LUA,LLA,RUA,RLA\nP1,tall,300,250,300,250\n")
    with pytest.raises(ValueError, match=r"line 2 \(P1\), column Height: 'tall' is not a number"):
        read_participants(path)
    path.write_text("Participant,Height ,LUA,LLA,RUA,RLA\nP1,1.7,-300,250,300,250\n")
    with pytest.raises(ValueError, match="LUA must be > 0"):
        read_participants(path)


def test_trial_of_unknown_participant_or_missing_marker(tmp_path: Path) -> None:
    root = make_dataset(tmp_path, {"SUB01": (1.7, 320.0, 250.0)}, ["SUB01FR1"])
    with pytest.raises(ValueError, match="no row for participant 'SUB02'"):
        load_trial(root, "SUB02FR1", read_participants(root / "participants.csv"))
    markers = dict(read_markers(root / "raw" / "SUB01FR1.csv.xz").positions)
    del markers["RFTP"]
    write_vicon(root / "raw" / "SUB01FR1.csv.xz", markers)
    with pytest.raises(ValueError, match="marker 'RFTP' is not in the file"):
        open_dataset(root).load("SUB01FR1")


# ---------------------------------------------------------------- the real development set
@pytest.mark.skipif(not DATA.is_dir(), reason="ue-adl dataset not present")
def test_real_dataset_loads_and_aligns() -> None:
    dataset = open_dataset(DATA)
    angle_files = list((DATA / "angles").glob("*angles.csv"))
    assert len(dataset.trials) == len(angle_files) and not dataset.notes
    for trial_id in dataset.trials[::40]:
        trial = dataset.load(trial_id)
        assert trial.alignment > 0.9 and trial.q.shape[1] == 7 and trial.hand.shape == (trial.q.shape[0], 3)
        assert 0.3 < trial.recorded_time < 3.0 and 0.1 < trial.hand_length < 0.25
        assert trial.hand_length_source == "static" and trial.filled_samples == 0
        # the angle window and the onset detected on the raw fingertip agree to a fraction of the movement
        assert abs(trial.lag_rows - trial.window.onset) < 0.3 * trial.q.shape[0]
