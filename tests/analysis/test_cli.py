"""`dexspec diff` / `dexspec report` as a user runs them: output, formats, clear errors without tracebacks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import REPO
from typer.testing import CliRunner

from analysis.conftest import make_sweep
from dexspec.cli import app


@pytest.mark.slow
def test_diff_cli_formats_and_errors(tmp_path: Path, valve_dump: dict) -> None:
    a, b = str(REPO / "specs" / "valve_npg.yaml"), str(REPO / "specs" / "box_npg.yaml")
    text = CliRunner().invoke(app, ["diff", a, b])
    assert text.exit_code == 0 and "object.type: valve -> box" in text.output
    as_json = CliRunner().invoke(app, ["diff", a, b, "--format", "json"])
    assert json.loads(as_json.output)["a"]["label"] == a
    bad = CliRunner().invoke(app, ["diff", a, str(tmp_path / "missing")])
    assert bad.exit_code == 2 and "no such spec file, run folder" in bad.output and "Traceback" not in bad.output
    fmt = CliRunner().invoke(app, ["diff", a, b, "--format", "xml"])
    assert fmt.exit_code == 2 and "text, md, json" in fmt.output


@pytest.mark.slow
def test_report_cli_on_a_sweep(tmp_path: Path, valve_dump: dict) -> None:
    sweep = make_sweep(
        tmp_path / "sweep", valve_dump, {"reward=valve": {}}, [0, 1, 2], {"reward=valve": [0.5, 0.6, 0.7]}
    )
    result = CliRunner().invoke(app, ["report", str(sweep), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "report.md").is_file()
    missing = CliRunner().invoke(app, ["report", str(tmp_path / "nope"), "--out", str(tmp_path / "o2")])
    assert missing.exit_code == 1 and "no such run folder" in missing.output
