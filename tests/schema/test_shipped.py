"""Every shipped spec validates, its JSON Schema accepts it, and `show` output loads back to the same spec."""

from __future__ import annotations

import jsonschema
import numpy as np
import pytest
import yaml
from conftest import SPECS

from dexspec.schema import Spec
from dexspec.schema.demo_meta import read_demo_meta, write_demo_meta_only
from dexspec.schema.json_schema import spec_json_schema
from dexspec.schema.loader import check_spec, compose_spec_dict, load_spec
from dexspec.schema.render import spec_yaml
from dexspec.schema.sizes import action_size, observation_size
from schema.conftest import SHIPPED

PAPER_SPECS = {
    "valve_npg",
    "valve_dapg",
    "valve_dapg_wide",
    "foam_valve_npg",
    "box_npg",
    "box_dapg",
    "door_npg",
    "allegro_valve_npg",
}


def test_one_spec_per_experiment_of_the_paper() -> None:
    assert {p.stem for p in SHIPPED} >= PAPER_SPECS


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_spec_validates(path) -> None:
    result = check_spec(path, require_demos=False)
    assert result.errors == [], "\n".join(map(str, result.errors))
    # The only tolerated warning: demos that `dexspec demos generate` has not written yet.
    assert all(w.path == "algorithm.dapg.demos" for w in result.warnings)
    assert result.spec is not None and result.spec.name == path.stem


@pytest.mark.slow
@pytest.mark.parametrize("group", ["reward", "action", "sim2real"])
def test_every_config_group_option_composes(group) -> None:
    for option in sorted((SPECS / group).glob("*.yaml")):
        base = "door_npg.yaml" if option.stem.startswith("door") else "valve_npg.yaml"
        result = check_spec(SPECS / base, [f"{group}={option.stem}"], require_demos=False)
        assert result.errors == [], f"{group}={option.stem}: " + "\n".join(map(str, result.errors))


def test_paper_reward_and_success_criteria() -> None:
    valve = load_spec(SPECS / "valve_npg.yaml")
    terms = {(t.term, t.weight, t.params.get("threshold")) for t in valve.reward.values()}
    assert terms == {
        ("object_angle_error", -1.0, None),
        ("object_angle_within", 10.0, 0.1),
        ("object_angle_within", 50.0, 0.05),
    }
    assert valve.success.criterion == "fraction_below" and valve.success.min_fraction == 0.2
    assert valve.success.threshold == pytest.approx(np.deg2rad(20))
    door = load_spec(SPECS / "door_npg.yaml")
    assert door.success.criterion == "any_above" and door.success.threshold == pytest.approx(np.deg2rad(30))
    wide = load_spec(SPECS / "valve_dapg_wide.yaml", require_demos=False)
    assert (wide.object.initial_angle.low, wide.object.initial_angle.high) == pytest.approx((-np.pi / 4, np.pi / 4))


def test_overrides_swap_config_groups() -> None:
    r3 = load_spec(SPECS / "valve_npg.yaml", ["reward=r3"])
    assert r3.reward["velocity_cost"].term == "joint_velocity_norm"
    c = load_spec(SPECS / "valve_npg.yaml", ["sim2real=C"])
    assert c.randomization.previous_action_in_state and c.randomization.kp is not None
    torque = load_spec(SPECS / "valve_npg.yaml", ["action=torque", "algorithm.step_size=0.05"])
    assert (torque.action.mode, torque.algorithm.step_size) == ("torque", 0.05)


def test_observation_and_action_sizes() -> None:
    valve = load_spec(SPECS / "valve_npg.yaml")
    assert (observation_size(valve), action_size(valve)) == (9 + 1 + 1 + 9, 9)
    door = load_spec(SPECS / "door_npg.yaml")  # sawyer_dclaw: 9 hand joints + wrist
    assert (observation_size(door), action_size(door)) == (10 + 3 + 1 + 3 + 10, 10)
    allegro = load_spec(SPECS / "allegro_valve_npg.yaml")
    assert action_size(allegro) == 16
    # sim2real C observes the last action even when the spec does not list it.
    b = load_spec(SPECS / "valve_npg.yaml", ["sim2real=B"])
    c = load_spec(SPECS / "valve_npg.yaml", ["sim2real=C", "observation.terms=[joint_angles,object_angle]"])
    assert observation_size(b) == 11 and observation_size(c) == 10 + 9


@pytest.mark.slow
@pytest.mark.parametrize("editor", [False, True])
def test_json_schema_is_valid_and_accepts_every_shipped_spec(editor) -> None:
    schema = spec_json_schema(editor=editor)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in SHIPPED:
        # composed specs for the strict schema; the files as written (defaults lists, partial) for the editor one
        data = yaml.safe_load(path.read_text()) if editor else compose_spec_dict(path)
        errors = [e.message for e in validator.iter_errors(data)]
        assert errors == [], f"{path.name}: {errors}"


def test_json_schema_accepts_group_files_and_rejects_bad_values() -> None:
    for group in ("reward", "action"):
        validator = jsonschema.Draft202012Validator(spec_json_schema(editor=True, section=group))
        for option in (SPECS / group).glob("*.yaml"):
            assert list(validator.iter_errors(yaml.safe_load(option.read_text()))) == [], option
    whole = jsonschema.Draft202012Validator(spec_json_schema(editor=True))  # @package _global_ files
    for option in (SPECS / "sim2real").glob("*.yaml"):
        assert list(whole.iter_errors(yaml.safe_load(option.read_text()))) == [], option
    strict = jsonschema.Draft202012Validator(spec_json_schema())
    good = compose_spec_dict(SPECS / "valve_npg.yaml")
    for key, bad in [
        ("goal", {"angle": "180dg"}),
        ("evaluation", {"rollouts": 0}),
        ("extra_section", {}),
        ("observation", {"terms": ["objct_angle"]}),
        ("object", {"initial_angle": [1, 2, 3]}),
    ]:
        assert not strict.is_valid({**good, key: bad}), key


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_show_output_loads_back_identically(path) -> None:
    spec = load_spec(path, require_demos=False)
    text = spec_yaml(spec)
    again = Spec.model_validate(yaml.safe_load(text))
    again.algorithm.dapg.demos = spec.algorithm.dapg.demos  # made absolute by load_spec
    assert again == spec
    angle = {"valve_random_goal_npg": "range: [-90deg, 90deg]", "cube_reorient_npg": "euler: [0deg, 0deg, 90deg]"}
    angle = angle.get(path.stem, "180deg")  # goals in degrees
    assert angle in text or path.stem.startswith(("door", "slider"))  # the slider's goal is metres


def test_demo_meta_round_trip_and_missing_header(tmp_path) -> None:
    from dexspec.schema.demo_meta import DemoMetaError

    write_demo_meta_only(tmp_path / "m.mcap", {"observation_size": 4, "action_size": 2, "spec_name": "x"})
    assert read_demo_meta(tmp_path / "m.mcap")["observation_size"] == 4
    write_demo_meta_only(tmp_path / "bad.mcap", {"observation_size": "four", "action_size": 2})
    with pytest.raises(DemoMetaError, match="integer 'observation_size'"):
        read_demo_meta(tmp_path / "bad.mcap")


def test_loading_inside_a_hydra_session_keeps_it(tmp_path) -> None:
    """`dexspec run` validates jobs from inside Hydra: load_spec must not tear down the caller's Hydra."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    (tmp_path / "outer.yaml").write_text("answer: 42\n")
    with initialize_config_dir(config_dir=str(tmp_path), version_base="1.3"):
        assert load_spec(SPECS / "valve_npg.yaml", ["reward=r3"]).name == "valve_npg"
        assert check_spec(SPECS / "valve_npg.yaml", ["reward=r9"]).errors  # the error path too
        assert GlobalHydra.instance().is_initialized()
        assert compose(config_name="outer").answer == 42
    assert not GlobalHydra.instance().is_initialized()
