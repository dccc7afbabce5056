"""Malformed specs, one defect each: every one is rejected at the right line with the right field path."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from conftest import SPECS

from dexspec.schema.catalog import max_bus_rate_hz
from dexspec.schema.demo_meta import write_demo_meta_only
from dexspec.schema.errors import SpecError
from dexspec.schema.loader import load_spec

HEAD = "defaults:\n  - valve_npg\n  - _self_\nname: bad\n"  # 4 lines: the defect starts on line 5

# (id, body after HEAD, overrides, expected location prefix, field path, message fragment, number of errors)
CASES = [
    (
        "unknown-key",
        "algorithm:\n  stepsize: 0.1\n",
        (),
        "bad.yaml:6:3",
        "algorithm.stepsize",
        "unknown field 'stepsize'; did you mean 'step_size'?",
        1,
    ),
    ("unknown-section", "rewards: {}\n", (), "bad.yaml:5:1", "rewards", "did you mean 'reward'?", 1),
    (
        "reward-term-typo",
        "reward:\n  angle_error: {term: object_angle_eror, weight: -1.0}\n",
        (),
        "bad.yaml:6:23",
        "reward.angle_error.term",
        "did you mean 'object_angle_error'?",
        1,
    ),
    (
        "observation-typo",
        "observation:\n  terms: [joint_angles, objct_angle, goal_distance]\n",
        (),
        "bad.yaml:6:25",
        "observation.terms[1]",
        "did you mean 'object_angle'?",
        1,
    ),
    ("bad-unit", "goal:\n  angle: 180dg\n", (), "bad.yaml:6:10", "goal.angle", "unknown unit 'dg'", 1),
    (
        "bad-unit-in-range",
        "object:\n  initial_angle: [0deg, 45dgr]\n",
        (),
        "bad.yaml:6:25",
        "object.initial_angle[1]",
        "unknown unit 'dgr'",
        1,
    ),
    (
        "bad-frequency-unit",
        "robot:\n  control_rate: 10hertz\n",
        (),
        "bad.yaml:6:17",
        "robot.control_rate",
        "unknown unit 'hertz'",
        1,
    ),
    (
        "negative-rollouts",
        "evaluation:\n  rollouts: -3\n",
        (),
        "bad.yaml:6:13",
        "evaluation.rollouts",
        "must be >= 1, got -3",
        1,
    ),
    (
        "dapg-without-demos",
        "algorithm:\n  name: dapg\n",
        (),
        "bad.yaml:6:9",
        "algorithm.name",
        "algorithm.dapg.demos is not set",
        1,
    ),
    (
        "demo-file-missing",
        "algorithm:\n  name: dapg\n  dapg:\n    demos: demos/none.mcap\n",
        (),
        "bad.yaml:8:12",
        "algorithm.dapg.demos",
        "does not exist",
        1,
    ),
    (
        "wrong-type-int",
        "algorithm:\n  horizon: forty\n",
        (),
        "bad.yaml:6:12",
        "algorithm.horizon",
        "expected an integer, got 'forty'",
        1,
    ),
    ("wrong-type-section", "robot: dclaw\n", (), "bad.yaml:5:8", "robot", "expected a mapping", 1),
    (
        "wrong-type-bool",
        "evaluation:\n  deterministic: maybe\n",
        (),
        "bad.yaml:6:18",
        "evaluation.deterministic",
        "expected true or false",
        1,
    ),
    ("literal-typo", "algorithm:\n  name: dapgg\n", (), "bad.yaml:6:9", "algorithm.name", "did you mean 'dapg'?", 1),
    ("yaml-unclosed-flow", "algorithm: {horizon: 40\nseed: 1\n", (), "bad.yaml:6:5", "", "invalid YAML", 1),
    (
        "yaml-indentation",
        "robot:\n  type: dclaw\n   control_rate: 10Hz\n",
        (),
        "bad.yaml:7:16",
        "",
        "invalid YAML: mapping values are not allowed here",
        1,
    ),
    (
        "duplicate-key",
        "seed: 1\nseed: 2\n",
        (),
        "bad.yaml:6:1",
        "seed",
        "duplicate key 'seed' (first set on line 5)",
        1,
    ),
    (
        "joint-limit-out-of-range",
        "robot:\n  joint_limits:\n    f0_base: [-1.0, 1.0]\n",
        (),
        "bad.yaml:7:14",
        "robot.joint_limits.f0_base",
        "outside the physical range of dclaw joint f0_base, [-0.48, 0.48]",
        1,
    ),
    (
        "joint-unknown",
        "robot:\n  joint_limits:\n    f0_bse: [0, 1]\n",
        (),
        "bad.yaml:7:5",
        "robot.joint_limits.f0_bse",
        "did you mean 'f0_base'?",
        1,
    ),
    (
        "range-reversed",
        "object:\n  initial_angle: [45deg, -45deg]\n",
        (),
        "bad.yaml:6:18",
        "object.initial_angle",
        "must not exceed high",
        1,
    ),
    (
        "hardware-without-section",
        "backend: hardware\n",
        (),
        "bad.yaml:5:10",
        "backend",
        "needs a 'hardware' section",
        1,
    ),
    (
        "allegro-on-hardware",
        "backend: hardware\nrobot:\n  type: allegro\nhardware:\n  motor_ids: " + str(list(range(1, 17))) + "\n",
        (),
        "bad.yaml:7:9",
        "robot.type",
        "the hardware backend for allegro is not available yet (only dclaw, mjcf)",
        1,
    ),
    (
        "control-rate-too-fast",
        "backend: hardware\nrobot:\n  control_rate: 500Hz\nhardware:\n  baud: 57600\n",
        (),
        "bad.yaml:7:17",
        "robot.control_rate",
        "faster than the Dynamixel bus can serve at 57600 baud",
        1,
    ),
    (
        "not-a-dynamixel-baud",
        "backend: hardware\nhardware:\n  baud: 1234\n",
        (),
        "bad.yaml:7:9",
        "hardware.baud",
        "not a Dynamixel baud rate",
        1,
    ),
    (
        "motor-ids-count",
        "backend: hardware\nhardware:\n  motor_ids: [10, 11, 12]\n",
        (),
        "bad.yaml:7:14",
        "hardware.motor_ids",
        "3 motor ids for the 9 joints of dclaw",
        1,
    ),
    (
        "observation-missing-for-reward",
        "observation:\n  terms: [object_angle, goal_distance]\n",
        ("reward=r3",),
        "reward/r3.yaml:5:23",
        "reward.velocity_cost.term",
        "needs the observation joint_angles or joint_velocities",
        1,
    ),
    (
        "observation-wrong-object",
        "observation:\n  terms: [joint_angles, object_angle, handle_position]\n",
        (),
        "bad.yaml:6:39",
        "observation.terms[2]",
        "needs site handle, which robot 'dclaw' and object 'valve' do not provide",
        1,
    ),
    (
        "success-threshold-zero",
        "success:\n  threshold: 0deg\n",
        (),
        "bad.yaml:6:14",
        "success.threshold",
        "must be > 0",
        1,
    ),
    (
        "success-min-fraction-zero",
        "success:\n  min_fraction: 0\n",
        (),
        "bad.yaml:6:17",
        "success.min_fraction",
        "must be > 0 for criterion fraction_below",
        1,
    ),
    (
        "success-min-fraction-above-one",
        "success:\n  min_fraction: 1.5\n",
        (),
        "bad.yaml:6:17",
        "success.min_fraction",
        "must be <= 1",
        1,
    ),
    (
        "reward-param-unknown",
        "reward:\n  near_bonus: {params: {thresh: 0.1}}\n",
        (),
        "bad.yaml:6:24",
        "reward.near_bonus.params",
        "unknown param 'thresh' for reward term 'object_angle_within'; expected: threshold",
        1,
    ),
    (
        "observation-empty",
        "observation:\n  terms: []\n",
        (),
        "bad.yaml:6:10",
        "observation.terms",
        "needs at least 1 item",
        1,
    ),
    (
        "override-bad-group-option",
        "",
        ("reward=r9",),
        "override 'reward=r9'",
        "reward",
        "no option 'r9' in config group 'reward'; did you mean 'r3'?",
        1,
    ),
    (
        "override-wrong-type",
        "",
        ("algorithm.step_size=abc",),
        "override 'algorithm.step_size=abc'",
        "algorithm.step_size",
        "expected a number, got 'abc'",
        1,
    ),
    (
        "override-unknown-key",
        "",
        ("algorithm.stepsize=0.1",),
        "override 'algorithm.stepsize=0.1'",
        "algorithm.stepsize",
        "did you mean 'step_size'?",
        1,
    ),
    ("override-not-key-value", "", ("reward",), "override 'reward'", "", "not a KEY=VALUE override", 1),
    (
        "unresolvable-interpolation",
        "description: ${nope}\n",
        (),
        "bad.yaml:5:14",
        "description",
        "cannot resolve the interpolation: Interpolation key 'nope' not found",
        1,
    ),
    (
        "override-zero-rollouts",
        "",
        ("evaluation.rollouts=0",),
        "override 'evaluation.rollouts=0'",
        "evaluation.rollouts",
        "must be >= 1",
        1,
    ),
]


@pytest.mark.parametrize(
    ("body", "overrides", "where", "path", "fragment", "count"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
@pytest.mark.slow
def test_rejected_at_line_and_path(spec_dir, body, overrides, where, path, fragment, count) -> None:
    spec_dir.write("bad.yaml", HEAD + body)
    errors = [p for p in spec_dir.problems("bad.yaml", overrides) if p.severity == "error"]
    assert errors, "the malformed spec was accepted"
    shown = "\n".join(map(str, errors))
    assert len(errors) == count, shown
    first = errors[0]
    assert first.where.startswith(where), shown
    assert first.path == path, shown
    assert fragment in first.message, shown
    assert str(first).startswith(f"{first.where}: {path + ': ' if path else ''}")


def test_at_least_25_distinct_defects() -> None:
    assert len({c[0] for c in CASES}) == len(CASES) >= 25


def test_all_errors_of_a_file_in_one_pass(spec_dir) -> None:
    spec_dir.write(
        "bad.yaml",
        HEAD + "algorithm:\n  stepsize: 0.1\n  horizon: abc\ngoal:\n  angle: 180dg\nevaluation:\n  rollouts: -3\n",
    )
    errors = spec_dir.problems("bad.yaml")
    assert [(p.line, p.path) for p in errors] == [
        (6, "algorithm.stepsize"),
        (7, "algorithm.horizon"),
        (9, "goal.angle"),
        (11, "evaluation.rollouts"),
    ]


def test_load_spec_raises_with_every_error_line(spec_dir) -> None:
    path = spec_dir.write("bad.yaml", HEAD + "seed: -1\nalgorithm:\n  gamma: 2\n")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert [e.split(": ")[0] for e in info.value.errors] == ["bad.yaml:5:7", "bad.yaml:7:10"]
    assert '"path": "algorithm.gamma"' in info.value.to_json()


def test_error_in_a_config_group_file_points_into_it(spec_dir) -> None:
    spec_dir.write("reward/broken.yaml", "# a reward with a typo\nangle_error: {term: object_angel_error}\n")
    errors = spec_dir.problems("valve_npg.yaml", ("reward=broken",))
    assert [str(e).split(": ")[0:2] for e in errors] == [["reward/broken.yaml:2:21", "reward.angle_error.term"]]


def test_error_in_an_included_spec_points_into_it(spec_dir) -> None:
    text = (spec_dir.root / "valve_npg.yaml").read_text().replace("horizon: 40", "horizon: 4O")
    spec_dir.write("valve_npg.yaml", text)
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "horizon: 4O" in s)
    errors = spec_dir.problems("valve_dapg_wide.yaml")  # includes valve_dapg, which includes valve_npg
    assert [(e.file, e.line, e.path) for e in errors] == [("valve_npg.yaml", line, "algorithm.horizon")]


def test_later_file_wins_the_position(spec_dir) -> None:
    # valve_dapg sets algorithm.name after valve_npg: the error must point at the file that set it last.
    spec_dir.write(
        "bad.yaml", "defaults:\n  - valve_dapg\n  - _self_\nname: bad\nalgorithm:\n  dapg:\n    lambda1: 1.5\n"
    )
    errors = spec_dir.problems("bad.yaml", require_demos=False)
    assert [(e.file, e.line, e.path) for e in errors] == [("bad.yaml", 7, "algorithm.dapg.lambda1")]


def test_defaults_entry_with_unknown_group_option(spec_dir) -> None:
    text = (spec_dir.root / "valve_npg.yaml").read_text().replace("- reward: valve", "- reward: valvee")
    spec_dir.write("typo.yaml", text.replace("name: valve_npg", "name: typo"))
    errors = spec_dir.problems("typo.yaml")
    assert len(errors) == 1
    assert (errors[0].file, errors[0].line, errors[0].path) == ("typo.yaml", 3, "defaults[0]")
    assert "no option 'valvee' in config group 'reward'; did you mean 'valve'?" in errors[0].message


def test_defaults_entry_with_unknown_spec(spec_dir) -> None:
    spec_dir.write("bad.yaml", HEAD.replace("valve_npg", "valve_nпg"))
    errors = spec_dir.problems("bad.yaml")
    assert (errors[0].file, errors[0].line) == ("bad.yaml", 2)
    assert "no spec named 'valve_nпg'; did you mean 'valve_npg'?" in errors[0].message


@pytest.mark.slow
def test_demo_dimensions_must_match(spec_dir) -> None:
    (spec_dir.root / "demos").mkdir()
    # valve_npg observes joint_angles (9) + object_angle (1) + goal_distance (1) + last_action (9) = 20; acts on 9.
    shutil.copy(SPECS / "demos/valve_20.mcap", spec_dir.root / "demos/ok.mcap")  # demos of valve_npg's task
    write_demo_meta_only(spec_dir.root / "demos/obs.mcap", {"observation_size": 11, "action_size": 9})
    write_demo_meta_only(spec_dir.root / "demos/act.mcap", {"observation_size": 20, "action_size": 16})
    (spec_dir.root / "demos/junk.mcap").write_bytes(b"not an mcap file at all")
    for name, fragment in [
        ("ok", None),
        ("obs", "observations of size 11 but this spec observes 20"),
        ("act", "actions of size 16 but dclaw takes 9"),
        ("junk", "not a readable MCAP"),
    ]:
        spec_dir.write("bad.yaml", HEAD + f"algorithm:\n  name: dapg\n  dapg:\n    demos: demos/{name}.mcap\n")
        errors = spec_dir.problems("bad.yaml")
        if fragment is None:
            assert errors == []
            spec = load_spec(spec_dir.root / "bad.yaml")
            assert spec.algorithm.dapg.demos == str((spec_dir.root / "demos/ok.mcap").resolve())
            assert Path(spec.algorithm.dapg.demos).is_absolute()
        else:
            assert [(e.line, e.path) for e in errors] == [(8, "algorithm.dapg.demos")]
            assert fragment in errors[0].message


def test_missing_demos_are_a_warning_when_not_required(spec_dir) -> None:
    spec_dir.write("bad.yaml", HEAD + "algorithm:\n  name: dapg\n  dapg:\n    demos: demos/none.mcap\n")
    problems = spec_dir.problems("bad.yaml", require_demos=False)
    assert [(p.severity, p.line) for p in problems] == [("warning", 8)]


@pytest.mark.slow
def test_bus_limit_matches_the_catalogue(spec_dir) -> None:
    limit = max_bus_rate_hz(1_000_000, 10)
    ok, too_fast = int(limit) - 1, int(limit) + 5
    for rate, n_errors in ((ok, 0), (too_fast, 1)):
        spec_dir.write("hw.yaml", HEAD + f"backend: hardware\nrobot:\n  control_rate: {rate}Hz\nhardware: {{}}\n")
        assert len(spec_dir.problems("hw.yaml")) == n_errors, rate


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("sim2real=C", "config group 'sim2real' is not in this spec's defaults list; add it with +sim2real=C"),
        ("robot.joint_limits.f0_base=[0,1]", "add it with a leading '+': +robot.joint_limits.f0_base=[0,1]"),
        ("robot.joint_limts.f0_base=[0,1]", "unknown field 'joint_limts'; did you mean 'joint_limits'?"),
        ("+seed=3", "'seed' is already set; drop the '+' to change it"),
    ],
)
def test_override_hints(spec_dir, override, fragment) -> None:
    errors = spec_dir.problems("door_npg.yaml", (override,))  # door_npg has no sim2real group, no joint_limits
    assert [(e.where, fragment in e.message) for e in errors] == [(f"override '{override}'", True)], errors


def test_error_below_an_added_key_points_at_the_override(spec_dir) -> None:
    errors = spec_dir.problems("door_npg.yaml", ("+robot.joint_limits.f0_base=[-1,1]",))
    assert [(e.where, e.path) for e in errors] == [
        ("override '+robot.joint_limits.f0_base=[-1,1]'", "robot.joint_limits.f0_base")
    ]


def test_a_config_group_file_is_not_validated_as_a_spec(spec_dir) -> None:
    errors = spec_dir.problems("reward/r1.yaml")
    assert [(e.file, e.line) for e in errors] == [("reward/r1.yaml", 0)]
    assert "option of the config group 'reward', not a spec" in errors[0].message
    assert "reward=r1" in errors[0].message


def test_odd_success_criterion_is_a_warning(spec_dir) -> None:
    spec_dir.write("odd.yaml", HEAD + "success:\n  criterion: any_above\n")
    problems = spec_dir.problems("odd.yaml")
    lines = (spec_dir.root / "valve_npg.yaml").read_text().splitlines()
    line = next(i for i, text in enumerate(lines, 1) if "min_fraction" in text)
    assert [(p.severity, p.file, p.line, p.path) for p in problems] == [
        ("warning", "odd.yaml", 6, "success.criterion"),
        ("warning", "valve_npg.yaml", line, "success.min_fraction"),  # inherited, unused by any_above
    ]
    assert "far from the goal" in problems[0].message


def test_a_folder_is_a_usage_error(spec_dir) -> None:
    assert [(p.severity, p.message) for p in spec_dir.problems("reward")] == [
        ("usage", "is a folder; expected a spec file (.yaml)")
    ]


def test_fields_of_another_object_type_are_errors_naming_each_field(spec_dir) -> None:
    """A box has no spokes and no material: the object section is chosen by its type (a discriminated union)."""
    spec_dir.write(
        "box_foam.yaml",
        """
        defaults:
          - valve_npg
          - _self_
        name: box_foam
        object:
          type: box
          material: foam
          spokes: 5
        """,
    )
    problems = spec_dir.problems("box_foam.yaml")
    assert [(p.path, p.line) for p in problems] == [("object.material", 7), ("object.spokes", 8)]
    assert all("belongs to type valve, this section is type box" in p.message for p in problems)


def test_robot_and_object_types_are_the_catalogue_s() -> None:
    from dexspec.schema import catalog
    from dexspec.schema.models import OBJECT_MODELS, ROBOT_MODELS

    assert set(ROBOT_MODELS) == set(catalog.ROBOT_TYPES) and set(OBJECT_MODELS) == set(catalog.OBJECTS)


def test_confirmation_too_small_to_ever_confirm_is_named_with_the_least_that_can():
    from conftest import SPECS

    from dexspec.schema.loader import SpecError, load_spec

    with pytest.raises(SpecError) as exc:
        load_spec(SPECS / "valve_npg.yaml", ["++evaluation.confirm_rollouts=20"])
    text = str(exc.value)
    assert "evaluation" in text and "confirm_rollouts: 20 rollouts can never confirm" in text
    assert "at least 35" in text and "Traceback" not in text
