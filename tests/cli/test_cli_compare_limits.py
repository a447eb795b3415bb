"""``mvreach compare --max-velocity/--max-acceleration/--max-jerk``: the limits of the limits table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from mvreach.cli import main
from mvreach.evaluation.limits_comparison import DEFAULT_LIMITS, Limits


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """Replace the comparison run by one that records its keyword arguments (the CLI's parsing only)."""
    import mvreach.evaluation.model_comparison as runner

    seen: dict[str, Any] = {}

    class _Result:
        skipped: dict[str, list[str]] = {}
        files = ()

    def fake(out: Path, **kwargs: Any) -> _Result:
        seen.update(kwargs)
        return _Result()

    monkeypatch.setattr(runner, "run_comparison", fake)
    return seen


def test_defaults_and_given_limits(tmp_path: Path, captured: dict[str, Any]) -> None:
    result = CliRunner().invoke(main, ["compare", "--out", str(tmp_path / "a"), "--quiet"])
    assert result.exit_code == 0, result.output
    assert captured["limits"] == DEFAULT_LIMITS
    options = ["--max-velocity", "1,2", "--max-acceleration", "5", "--max-jerk", "250"]
    result = CliRunner().invoke(main, ["compare", "--out", str(tmp_path / "b"), "--quiet", *options])
    assert result.exit_code == 0, result.output
    assert captured["limits"] == Limits((1.0, 2.0), 5.0, 250.0)


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--max-velocity", "0", "expected positive numbers"),
        ("--max-acceleration", "-1", "expected positive numbers"),
        ("--max-jerk", "inf", "expected finite numbers"),
        ("--max-jerk", "fast", "expected numbers separated by commas"),
    ],
)
def test_bad_limits_name_the_option(
    tmp_path: Path, captured: dict[str, Any], option: str, value: str, message: str
) -> None:
    result = CliRunner().invoke(main, ["compare", "--out", str(tmp_path), "--quiet", option, value])
    assert result.exit_code == 2
    assert option in result.output and message in result.output
    assert "limits" not in captured  # refused before the run


def test_help_names_the_limits() -> None:
    result = CliRunner().invoke(main, ["compare", "--help"])
    assert result.exit_code == 0
    for option in ("--max-velocity", "--max-acceleration", "--max-jerk"):
        assert option in result.output
