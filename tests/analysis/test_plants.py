"""Held-out plants of the sim-to-real study: one fixed plant each, one change from the de-randomized training spec,
evaluated with the confirmation protocol into their own folders."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import SPECS, load

from dexspec.analysis.plants import HELD_OUT_PLANTS, held_out_plants, nominal_plant

NAMES = ["kp0.35_kd1.8", "friction2.0", "latency1", "deadband0.05", "weak_servo0.5", "obs_noise0.05"]


def _flat(data: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in data.items():
        if isinstance(value, dict) and value and not set(value) <= {"low", "high"}:
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


@pytest.mark.parametrize("strategy", ["A", "B", "C"])
def test_each_plant_is_the_trained_spec_without_randomization_and_with_one_change(strategy: str) -> None:
    trained = load("valve_npg.yaml", f"sim2real={strategy}")
    plants = held_out_plants(trained)
    assert list(plants) == NAMES == list(HELD_OUT_PLANTS)
    nominal = _flat(nominal_plant(trained).model_dump(mode="json"))
    for spec in plants.values():
        r = spec.randomization
        assert r.previous_action_in_state == trained.randomization.previous_action_in_state
        assert spec.observation.names == trained.observation.names
        assert r.damping is None
    assert nominal["randomization.kp"] is None and nominal["randomization.friction"] is None
    changed = {
        name: {k for k, v in _flat(spec.model_dump(mode="json")).items() if nominal.get(k, "absent") != v}
        for name, spec in plants.items()
    }
    assert changed == {
        "kp0.35_kd1.8": {"randomization.kp", "randomization.kd"},
        "friction2.0": {"randomization.friction"},
        "latency1": {"randomization.action_latency"},
        "deadband0.05": {"randomization.deadband"},
        "weak_servo0.5": {"randomization.max_torque"},
        "obs_noise0.05": {"observation.noise"},
    }
    p = plants
    assert (p["kp0.35_kd1.8"].randomization.kp.low, p["kp0.35_kd1.8"].randomization.kp.high) == (0.35, 0.35)
    assert (p["kp0.35_kd1.8"].randomization.kd.low, p["kp0.35_kd1.8"].randomization.kd.high) == (1.8, 1.8)
    assert p["weak_servo0.5"].randomization.max_torque.high == 0.5 and p["latency1"].randomization.action_latency == 1
    assert p["deadband0.05"].randomization.deadband == 0.05 and p["obs_noise0.05"].observation.noise == 0.05


def test_a_torque_mode_spec_has_no_deadband_plant() -> None:
    assert "deadband0.05" not in held_out_plants(load("valve_npg.yaml", "sim2real=B", "action=torque"))


@pytest.mark.slow
def test_evaluate_on_plants_gives_a_wilson_interval_per_plant_in_its_own_folder(tmp_path: Path) -> None:
    from dexspec.analysis.plants import evaluate_on_plants
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train
    from dexspec.schema.loader import load_spec

    tiny = ["sim2real=C", "algorithm.iterations=1", "algorithm.trajectories_per_iter=4", "algorithm.horizon=10"]
    run = tmp_path / "run"
    train(load_spec(SPECS / "valve_npg.yaml", [*tiny, "evaluation.rollouts=2"]), run, make_task, quiet=True)
    rows = evaluate_on_plants(run, rollouts=4, checkpoint="latest")
    assert [r["plant"] for r in rows] == ["nominal", *NAMES]
    for r in rows:
        assert r["rollouts"] == 4 and 0 <= r["success_low"] <= r["success_rate"] <= r["success_high"] <= 1
        assert r["success_high"] - r["success_low"] > 0.3  # 4 rollouts: a wide interval, said so
    assert not (run / "eval" / "robustness.json").exists()  # dexspec eval's own results are not touched
    table = (run / "eval" / "plants.csv").read_text().splitlines()
    assert table[0].startswith("plant,rollouts,success_rate,success_low,success_high") and len(table) == 8
    evaluated = yaml.safe_load((run / "eval" / "plants" / "latency1" / "spec.yaml").read_text())["randomization"]
    assert evaluated == {"kp": None, "kd": None, "friction": None, "damping": None, "action_latency": 1,
                         "previous_action_in_state": True}  # fmt: skip
    under = json.loads((run / "eval" / "plants" / "latency1" / "robustness.json").read_text())["evaluated_under"]
    assert under["same_spec"] is False and under["spec"] == "held-out plant latency1"
