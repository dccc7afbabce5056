"""The held-out plant fields of ``randomization`` (action_latency, deadband, max_torque): what the schema accepts,
what it refuses (with the file, line and field), and that a spec not using them resolves as it did before."""

from __future__ import annotations

import pytest
from conftest import load

from dexspec.schema.loader import load_spec


def _messages(problems) -> list[str]:
    return [f"{p.where}: {p.path}: {p.message}" for p in problems if p.severity == "error"]


def test_negative_latency_and_deadband_are_refused_with_file_line_and_field(spec_dir) -> None:
    spec_dir.write(
        "bad.yaml",
        """
        defaults:
          - valve_npg
          - _self_
        name: bad
        randomization:
          action_latency: -1
          deadband: -0.01
        """,
    )
    errors = _messages(spec_dir.problems("bad.yaml", require_demos=False))
    assert len(errors) == 2
    assert errors[0].startswith("bad.yaml:6:19: randomization.action_latency: must be >= 0, got -1")
    assert errors[1].startswith("bad.yaml:7:13: randomization.deadband: must be >= 0.0, got -0.01")
    assert all("\n" not in e for e in errors)


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("randomization.action_latency=40", "not shorter than algorithm.horizon (40)"),
        ("randomization.action_latency=1.5", "expected a whole number"),
        ("randomization.deadband=abc", "expected an angle"),
        ("randomization.max_torque=[0.5,0.2]", "must not exceed high"),
    ],
)
def test_plant_fields_that_cannot_mean_anything_are_refused(spec_dir, override: str, expected: str) -> None:
    errors = _messages(spec_dir.problems("valve_npg.yaml", (override,), require_demos=False))
    assert len(errors) == 1 and expected in errors[0], errors
    assert errors[0].startswith(f"override '{override}': randomization.")


def test_a_deadband_needs_a_pd_servo(spec_dir) -> None:
    errors = _messages(spec_dir.problems("valve_npg.yaml", ("action=torque", "randomization.deadband=1deg"), False))
    assert len(errors) == 1 and "needs a PD action mode" in errors[0] and "randomization.deadband" in errors[0]


def test_plant_fields_parse_units_and_a_degenerate_range_is_one_value() -> None:
    spec = load(
        "valve_npg.yaml",
        "randomization.deadband=3deg",
        "randomization.action_latency=2",
        "randomization.kp=[0.35,0.35]",
        "randomization.kd=1.8",  # a bare number is the fixed plant too
        "randomization.max_torque=[0.5,0.5]",
    )
    r = spec.randomization
    assert r.deadband == pytest.approx(0.05235987755982989) and r.action_latency == 2
    assert (r.kp.low, r.kp.high) == (0.35, 0.35) and (r.kd.low, r.kd.high) == (1.8, 1.8)
    assert (r.max_torque.low, r.max_torque.high) == (0.5, 0.5)


def test_a_spec_without_plant_effects_resolves_to_the_spec_yaml_it_had_before(tmp_path) -> None:
    # spec.yaml and spec_sha256 of every existing run stay valid: the effects at their defaults are not written.
    from dexspec.runtime.run_folder import spec_to_yaml

    spec = load("valve_npg.yaml", "sim2real=B")
    text = spec_to_yaml(spec)
    for name in ("action_latency", "deadband", "max_torque"):
        assert name not in text
    (tmp_path / "spec.yaml").write_text(text)
    assert spec_to_yaml(load_spec(tmp_path / "spec.yaml", [], require_demos=False)) == text
    used = spec_to_yaml(load("valve_npg.yaml", "randomization.action_latency=1", "randomization.max_torque=0.5"))
    assert "action_latency: 1" in used and "max_torque:" in used and "deadband" not in used
