"""ROS 2 without ROS: the JointTrajectory JSON export and the rosbag2 bag hold the same message, exactly.

The bag is read back with rosbags (``AnyReader`` with the ROS 2 Jazzy message types, while it is written with
Humble's: the same message and hash), so the round trip also checks that the bag is what a reader outside
mvreach finds. float64 values survive CDR unchanged, so every comparison is exact (``==``, no tolerance).
Times are checked against exact rational arithmetic (``fractions.Fraction``).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

import mvreach as mr
from mvreach._extras import MissingExtraError
from mvreach.cli import main
from mvreach.export import motion_text, sec_nanosec, to_joint_trajectory, write_motion

STAMP, FRAME = 1_700_000_000.25, "base_link"  # 0.25 s is exact in a float: the stamp is 1700000000 s 250000000 ns


@pytest.fixture
def rosbags() -> Any:
    return pytest.importorskip("rosbags")


def exact_parts(t: float) -> tuple[int, int]:
    """(sec, nanosec) of the float ``t`` rounded to the nearest nanosecond in exact rational arithmetic."""
    return divmod(round(Fraction(t) * 10**9), 10**9)


def human_motion(rate: float = 250.0) -> mr.Motion:
    start = np.array([0.0, -1.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    goal = np.array([0.3, -0.2, 0.1, 0.5, 0.2, 0.1, 0.0])
    return mr.reach(start, goal, 0.8, sigma=0.2, arm=mr.HumanArm(), rate=rate)


def read_bag(path: Path) -> tuple[list[Any], list[tuple[int, Any]]]:
    """The connections of the bag and its (timestamp, message) pairs, read by rosbags' AnyReader."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = list(reader.connections)
        messages = [(stamp, reader.deserialize(raw, c.msgtype)) for c, stamp, raw in reader.messages()]
    return connections, messages


def as_plain(message: Any) -> Any:
    """A rosbags message as plain dicts and lists (the shape of :func:`to_joint_trajectory`)."""
    if dataclasses.is_dataclass(message):
        fields = [field.name for field in dataclasses.fields(message) if field.name != "__msgtype__"]
        return {name: as_plain(getattr(message, name)) for name in fields}
    if isinstance(message, np.ndarray):
        return message.tolist()
    if isinstance(message, list):
        return [as_plain(item) for item in message]
    return message


# ---------------------------------------------------------------- time_from_start
@pytest.mark.parametrize("rate", [1000.0, 137.0, 3.0, 1e6])
def test_time_from_start_is_the_nearest_nanosecond_at_every_rate(rate):
    duration, settle = (0.05, 0.0) if rate == 1e6 else (0.8, 0.3)  # 50001 samples at 1 MHz
    motion = mr.reach([0.0, 0.5], [1.0, 0.0], duration, sigma=0.2, settle=settle, rate=rate)
    points = to_joint_trajectory(motion)["points"]
    parts = [(p["time_from_start"]["sec"], p["time_from_start"]["nanosec"]) for p in points]
    assert parts == [exact_parts(t) for t in motion.t.tolist()]
    assert all(0 <= nanosec < 10**9 for _, nanosec in parts)


@pytest.mark.parametrize("settle", [0.0, 0.3])
@pytest.mark.parametrize("past", [3e-12, 1e-10, 7e-10, 1e-9])
def test_time_from_start_increases_strictly_when_the_end_is_just_past_a_sample(tmp_path, settle, past):
    """Issue 23, fuzzing finding 3: a duration just past a 1 kHz grid time gave two points whose time_from_start
    were the same nanosecond (the last interval was ``past`` s), which ROS controllers reject. The JSON export and
    the rosbag2 bag (when rosbags is installed) now hold strictly increasing times, the last one the end."""
    duration = 0.8 + past
    motion = mr.reach([0.0, 0.5], [1.0, 0.0], duration, sigma=0.2, settle=settle)
    points = json.loads(motion_text(motion, "trajectory"))["points"]
    stamps = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] for p in points]
    assert all(later - earlier >= 500_000 for earlier, later in zip(stamps, stamps[1:], strict=False))
    sec, nanosec = exact_parts(duration + settle)
    assert stamps[-1] == sec * 10**9 + nanosec
    assert points[-1]["positions"] == pytest.approx([1.0, 0.0], abs=1e-9)
    try:
        import rosbags  # noqa: F401
    except ImportError:
        return
    bag = write_motion(motion, tmp_path / "reach", "rosbag2")
    ((_, message),) = read_bag(bag)[1]
    bag_stamps = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in message.points]
    assert bag_stamps == stamps


def test_time_from_start_carries_into_seconds_and_decides_near_ties_exactly():
    edges = [0.0, 0.9999999999, 0.99999999995, 1 - 2**-53, 1.9999999996, 999.9999999996, 0.5e-9, 1.5e-9, 2.5e-9,
             0.9999999995, 1e-10, 2.0**31 - 1e-6]  # fmt: skip
    randoms = np.random.default_rng(7).uniform(0.0, 1000.0, 20000).tolist()
    times = np.array(edges + randoms)
    sec, nanosec = sec_nanosec(times)
    assert list(zip(sec.tolist(), nanosec.tolist(), strict=True)) == [exact_parts(t) for t in times.tolist()]
    assert nanosec.min() >= 0 and nanosec.max() < 10**9
    assert (sec[1], nanosec[1]) == (1, 0)  # 0.9999999999 s rounds to a whole second: carried, not 10**9 ns
    assert sec_nanosec(0.25) == (0, 250_000_000) and sec_nanosec(np.zeros((2, 3)))[1].shape == (2, 3)
    with pytest.raises(ValueError, match="int32"):
        sec_nanosec([2.0**31])
    with pytest.raises(ValueError, match="finite"):
        sec_nanosec([np.nan])


# ---------------------------------------------------------------- the JSON message
def test_json_trajectory_has_every_field_of_the_message():
    motion = human_motion()
    effort = np.random.default_rng(3).normal(0.0, 5.0, motion.q.shape)
    data = json.loads(motion_text(motion, "trajectory", effort=effort, stamp=STAMP, frame_id=FRAME))
    assert list(data) == ["header", "joint_names", "points"]
    assert data["header"] == {"stamp": {"sec": 1_700_000_000, "nanosec": 250_000_000}, "frame_id": FRAME}
    assert data["joint_names"] == list(mr.HumanArm().joint_names)
    point_fields = ["positions", "velocities", "accelerations", "effort", "time_from_start"]
    assert all(list(point) == point_fields for point in data["points"])
    for field, values in zip(point_fields, (motion.q, motion.qd, motion.qdd, effort), strict=False):
        assert np.array_equal([point[field] for point in data["points"]], values)  # JSON floats round-trip
    plain = to_joint_trajectory(motion)
    assert plain["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert all(point["effort"] == [] for point in plain["points"])


def test_trajectory_options_are_checked():
    motion = mr.reach([0.0], [1.0], 0.5, sigma=0.2, rate=100)
    with pytest.raises(ValueError, match=r"effort must have the shape of motion.q \(81, 1\)"):
        to_joint_trajectory(motion, np.zeros((80, 1)))
    with pytest.raises(ValueError, match="effort must be finite"):
        to_joint_trajectory(motion, np.full((81, 1), np.inf))
    with pytest.raises(ValueError, match="stamp must be >= 0"):
        to_joint_trajectory(motion, stamp=-1.0)
    with pytest.raises(TypeError, match="frame_id must be a str"):
        to_joint_trajectory(motion, frame_id=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="effort, frame_id: only the formats 'trajectory' and 'rosbag2'"):
        motion_text(motion, "csv", effort=np.zeros((81, 1)), frame_id="x")


# ---------------------------------------------------------------- the bag
def test_bag_round_trip_is_exact(tmp_path, rosbags):
    motion = human_motion()
    effort = np.random.default_rng(11).normal(0.0, 5.0, motion.q.shape)
    bag = write_motion(motion, tmp_path / "reach", "rosbag2", effort=effort, stamp=STAMP, frame_id=FRAME)
    assert bag == tmp_path / "reach" and sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "reach.db3"]
    metadata = (bag / "metadata.yaml").read_text()
    assert "storage_identifier: sqlite3" in metadata and "\n  version: 8\n" in metadata
    connections, messages = read_bag(bag)
    assert [(c.topic, c.msgtype, c.msgcount) for c in connections] == [
        ("/joint_trajectory", "trajectory_msgs/msg/JointTrajectory", 1)
    ]
    ((recorded, message),) = messages
    assert recorded == 1_700_000_000_250_000_000  # recorded at the header stamp [ns]
    assert (message.header.stamp.sec, message.header.stamp.nanosec, message.header.frame_id) == (
        1_700_000_000, 250_000_000, FRAME,
    )  # fmt: skip
    assert message.joint_names == list(mr.HumanArm().joint_names)
    assert len(message.points) == motion.t.shape[0]
    for k, point in enumerate(message.points):
        assert point.positions.dtype == np.float64
        assert np.array_equal(point.positions, motion.q[k]) and np.array_equal(point.velocities, motion.qd[k])
        assert np.array_equal(point.accelerations, motion.qdd[k]) and np.array_equal(point.effort, effort[k])
        time = point.time_from_start
        assert (time.sec, time.nanosec) == exact_parts(float(motion.t[k])) and 0 <= time.nanosec < 10**9


@pytest.mark.parametrize("with_effort", [True, False])
def test_json_export_and_bag_message_agree_field_for_field(tmp_path, rosbags, with_effort):
    motion = mr.reach([0.0, 0.5], [1.0, 0.0], 0.9999999999, sigma=0.2, settle=0.3, rate=137.0)
    effort = np.random.default_rng(5).normal(size=motion.q.shape) if with_effort else None
    options = {"effort": effort, "stamp": 12.9999999999, "frame_id": FRAME}
    write_motion(motion, tmp_path / "bag", "rosbag2", **options)
    write_motion(motion, tmp_path / "trajectory.json", "trajectory", **options)
    ((_, message),) = read_bag(tmp_path / "bag")[1]
    from_bag = as_plain(message)
    from_json = json.loads((tmp_path / "trajectory.json").read_text())
    assert from_bag == from_json == to_joint_trajectory(motion, **options)
    assert from_json["header"]["stamp"] == {"sec": 13, "nanosec": 0}
    assert all(point["effort"] == ([] if effort is None else effort[k].tolist()) for k, point in
               enumerate(from_json["points"]))  # fmt: skip


def test_bag_refusals_write_nothing(tmp_path, rosbags):
    motion = mr.reach([0.0], [1.0], 0.5, sigma=0.2, rate=100)
    (tmp_path / "taken").mkdir()
    with pytest.raises(ValueError, match="exists already"):
        write_motion(motion, tmp_path / "taken", "rosbag2")
    with pytest.raises(ValueError, match="does not exist"):
        write_motion(motion, tmp_path / "missing" / "bag", "rosbag2")
    with pytest.raises(ValueError, match="effort must have the shape"):
        write_motion(motion, tmp_path / "bag", "rosbag2", effort=np.zeros((3, 1)))
    broken = dataclasses.replace(motion, qd=np.where(motion.t[:, None] > 0.3, np.nan, motion.qd))
    with pytest.raises(ValueError, match="not finite"):
        write_motion(broken, tmp_path / "bag", "rosbag2")
    batch = mr.reach([[0.0], [0.5]], [[1.0], [1.0]], 0.5, sigma=0.2, rate=100)
    with pytest.raises(ValueError, match="single motion"):
        write_motion(batch, tmp_path / "bag", "rosbag2")
    from mvreach.rosbag import write_rosbag

    with pytest.raises(ValueError, match="topic must be an absolute ROS topic"):
        write_rosbag(motion, tmp_path / "bag", topic="joint_trajectory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"] and not list((tmp_path / "taken").iterdir())


# ---------------------------------------------------------------- the command line
PLAN = ["plan", "--start", "0,1.5", "--goal", "0.4,1.0", "--duration", "0.8", "--lengths", "0.35,0.35"]


def test_cli_writes_a_bag_of_the_planned_motion(tmp_path, rosbags):
    runner = CliRunner()
    out = tmp_path / "reach_bag"
    result = runner.invoke(main, [*PLAN, "--rate", "137", "--format", "rosbag2", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert f"wrote {out} (rosbag2, " in result.output
    motion = mr.reach([0, 1.5], [0.4, 1.0], 0.8, sigma="auto", arm=mr.PlanarArm([0.35, 0.35]), rate=137.0)
    ((_, message),) = read_bag(out)[1]
    assert as_plain(message) == to_joint_trajectory(motion)
    again = runner.invoke(main, [*PLAN, "--format", "rosbag2", "-o", str(out)])
    assert again.exit_code == 2 and "exists already" in again.output and "--output" in again.output
    assert "Traceback" not in again.output
    no_path = runner.invoke(main, [*PLAN, "--format", "rosbag2"])
    assert no_path.exit_code == 2 and "--format rosbag2 needs --output PATH" in no_path.output


def test_missing_rosbags_is_one_line_naming_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags now raises ImportError
    motion = mr.reach([0.0], [1.0], 0.5, sigma=0.2, rate=100)
    with pytest.raises(MissingExtraError, match=r"^--format rosbag2 needs rosbags, which is not installed: "
                       r"pip install 'mvreach\[ros\]'$"):  # fmt: skip
        write_motion(motion, tmp_path / "bag", "rosbag2")
    result = CliRunner().invoke(main, [*PLAN, "--format", "rosbag2", "-o", str(tmp_path / "bag")])
    assert result.exit_code != 0 and "Traceback" not in result.output
    assert "pip install 'mvreach[ros]'" in result.output and len(result.output.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_exports_refuse_samples_within_one_nanosecond(tmp_path):
    """A Motion whose samples round to the same nanosecond (a rate above 1e9 Hz, or a hand-made t) is refused by
    both exports, naming the two times, instead of a trajectory that ROS controllers reject."""
    motion = mr.reach([0.0, 0.5], [1.0, 0.0], 0.8, sigma=0.2, settle=0.0, rate=100.0)
    times = motion.t.copy()
    times[-2] = times[-1] - 3e-12
    squeezed = dataclasses.replace(motion, t=times)
    with pytest.raises(
        ValueError, match=r"motion.t has samples at 0.799999999997 s and 0.8 s, which round to the same"
    ):
        to_joint_trajectory(squeezed)
    pytest.importorskip("rosbags")
    with pytest.raises(ValueError, match="which round to the same time_from_start in nanoseconds"):
        write_motion(squeezed, tmp_path / "reach", "rosbag2")
    assert not (tmp_path / "reach").exists()


#: The public names of mvreach/export.py before it became a package (issue 24): each stays, in __all__.
EXPORT_NAMES = (
    "FORMATS", "HAND_COLUMNS", "NANOSECONDS", "SUFFIX_FORMATS", "TEXT_FORMATS", "TRAJECTORY_FORMATS",
    "check_finite", "csv_header", "effort_of", "format_for", "header_of", "joint_names_of", "motion_text",
    "non_finite", "plain_zeros", "sec_nanosec", "times_from_start", "to_csv", "to_dict", "to_joint_trajectory",
    "write_motion",
)  # fmt: skip


def test_export_lists_its_public_names_in_all():
    """``from mvreach.export import *`` gives the public names of the old module, nothing else (no submodule)."""
    namespace: dict[str, Any] = {}
    exec("from mvreach.export import *", namespace)
    assert sorted(set(namespace) - {"__builtins__"}) == sorted(EXPORT_NAMES)


def test_the_documented_rosbag_path_is_the_export_packages_module():
    """``mvreach.rosbag`` (the documented path) re-exports the code of ``mvreach.export.rosbag``, which
    :func:`mvreach.export.write_motion` calls."""
    import mvreach.export.rosbag
    import mvreach.rosbag

    for name in mvreach.rosbag.__all__:
        assert getattr(mvreach.rosbag, name) is getattr(mvreach.export.rosbag, name)
    assert mvreach.rosbag.__all__ == mvreach.export.rosbag.__all__
