"""``mvreach plan -o`` to special files: /dev/null, a FIFO, a full device (fuzzing finding 13 of issue 23).

A character device such as /dev/null claims to seek but always reports position 0; a zip archive (NPZ) written
to it the usual way computed a negative central-directory size and ended in "internal error: argument out of
range".
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mvreach.cli import main

#: Twelve joints without an arm: joint names long enough that the NPZ's last member outgrows its central
#: directory, which is what made /dev/null fail (seven joints happened to pass).
JOINTS = 12
PLAN = ["plan", "--start", ",".join(["0"] * JOINTS), "--goal", ",".join(["0.3"] * JOINTS), "--rate", "50"]
FILE_FORMATS = ("json", "csv", "npz", "trajectory")


@pytest.mark.parametrize("fmt", FILE_FORMATS)
def test_every_file_format_can_be_written_to_dev_null(fmt):
    result = CliRunner().invoke(main, [*PLAN, "-o", os.devnull, "--format", fmt])
    assert result.exit_code == 0, result.output
    assert f"wrote {os.devnull} ({fmt}, 56 samples, {JOINTS} joints)" in result.output


def test_a_rosbag2_bag_to_dev_null_is_refused_naming_the_option():
    pytest.importorskip("rosbags")
    result = CliRunner().invoke(main, [*PLAN, "-o", os.devnull, "--format", "rosbag2"])
    assert result.exit_code == 2, result.output
    assert "--output" in result.output and "internal error" not in result.output


def test_npz_through_a_fifo_equals_the_regular_file(tmp_path):
    regular = tmp_path / "regular.npz"
    assert CliRunner().invoke(main, [*PLAN, "-o", str(regular)]).exit_code == 0
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(Path(fifo).read_bytes()), daemon=True)
    reader.start()
    result = CliRunner().invoke(main, [*PLAN, "-o", str(fifo), "--format", "npz"])
    reader.join(timeout=120)
    assert result.exit_code == 0, result.output
    assert not reader.is_alive() and received
    streamed = tmp_path / "streamed.npz"
    streamed.write_bytes(received[0])
    with np.load(regular) as expected, np.load(streamed) as got:
        assert sorted(got.files) == sorted(expected.files)
        for name in expected.files:
            np.testing.assert_array_equal(got[name], expected[name])


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full (Linux)")
@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_a_device_that_refuses_the_bytes_gives_one_line_naming_the_option(fmt):
    result = CliRunner().invoke(main, [*PLAN, "-o", "/dev/full", "--format", fmt])
    assert result.exit_code == 1
    assert result.output.strip() == f"error: --output /dev/full: cannot write {fmt}: No space left on device"
