"""`--help` as a user reads it: sentences wrap at the terminal's width, never at the source's line breaks."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from dexspec.cli import app

WIDE = {"COLUMNS": "400", "TERMINAL_WIDTH": "400"}


def _panel(text: str, title: str) -> list[str]:
    lines = text.split(f"─ {title} ")[1].splitlines()[1:]
    return [line for line in lines if line.startswith("│")]


@pytest.mark.parametrize("args", [[], ["demos"]])
def test_command_list_gives_each_summary_on_one_line_when_it_fits(args: list[str]) -> None:
    result = CliRunner().invoke(app, [*args, "--help"], env=WIDE)
    assert result.exit_code == 0, result.output
    rows = _panel(result.stdout, "Commands")
    continuation = [line for line in rows if line.startswith("│  ")]
    assert continuation == [], "\n".join(rows)
    if not args:
        assert "(observations a reward needs, demos" in result.stdout


def test_command_help_paragraphs_are_not_broken_mid_sentence() -> None:
    result = CliRunner().invoke(app, ["validate", "--help"], env=WIDE)
    text = result.stdout
    assert "semantic rules (observations a reward needs, demos, joint ranges, hardware bus). Every problem" in text
    # example blocks keep their own lines
    assert "\n   dexspec validate specs/*.yaml" in text.replace("│", "")
