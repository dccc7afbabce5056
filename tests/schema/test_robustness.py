"""No input makes the loader raise anything but a report: random edits of a shipped spec never crash it."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest
from conftest import SPECS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dexspec.schema.loader import check_spec

BASE = (SPECS / "valve_npg.yaml").read_text()
NOISE = st.sampled_from(list(":-[]{}#'\"\n ,.09az_=&*!|>%@`\t~+$"))
EDIT = st.tuples(st.integers(0, len(BASE) - 1), st.sampled_from(["delete", "insert", "replace"]), NOISE)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    edits=st.lists(EDIT, min_size=1, max_size=5),
    override=st.sampled_from([None, "reward=r3", "algorithm.step_size=[1]", "seed=null", "+x=1", "~name"]),
)
@pytest.mark.slow
def test_random_edits_are_reported_not_raised(edits, override) -> None:
    text = list(BASE)
    for pos, op, char in edits:
        pos = min(pos, len(text) - 1)
        if op == "delete":
            del text[pos]
        elif op == "insert":
            text.insert(pos, char)
        else:
            text[pos] = char
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for group in ("reward", "action", "sim2real"):
            shutil.copytree(SPECS / group, root / group)
        (root / "valve_npg.yaml").write_text("".join(text))
        result = check_spec(root / "valve_npg.yaml", [override] if override else [])
        for problem in result.problems:  # every problem renders as FILE:LINE:COL or override '...'
            assert str(problem).startswith(
                (
                    str(root / "valve_npg.yaml") + ":",
                    "valve_npg.yaml:",
                    "override '",
                    str(root),
                    "reward/",
                    "action/",
                    "sim2real/",
                )
            ), str(problem)
        assert (result.spec is None) == any(p.severity == "error" for p in result.problems)
