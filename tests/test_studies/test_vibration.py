"""The vibration metric: high-frequency FFT magnitude of joint-angle trajectories, higher smoothness = smoother."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import REPO

from studies.vibration import (
    high_frequency_magnitude,
    high_frequency_magnitudes,
    paper_fourier_measure,
    random_action_joint_angles,
    smoothness,
)


def test_nyquist_oscillation_of_known_amplitude() -> None:
    t = np.arange(64)
    x = (0.3 * (-1.0) ** t)[None, :, None] + 1.0  # offset must not count (mean removed)
    assert high_frequency_magnitude(x) == pytest.approx(0.3)


def test_slow_motion_has_no_high_frequency_content_and_noise_has() -> None:
    t = np.arange(128)
    slow = np.sin(2 * np.pi * 2 * t / 128)[None, :, None]  # 2 cycles per episode: lowest bins only
    noisy = np.random.default_rng(0).normal(0, 0.1, size=(4, 128, 3))
    assert high_frequency_magnitude(slow) < 1e-9
    assert high_frequency_magnitude(noisy) > 0.1
    assert smoothness(high_frequency_magnitude(noisy)) < smoothness(high_frequency_magnitude(noisy * 0.01))


def test_random_action_trajectories_from_the_sim_task() -> None:
    from dexspec.schema.loader import load_spec

    spec = load_spec(REPO / "specs" / "valve_npg.yaml", ["action=position"])
    fine = random_action_joint_angles(spec, episodes=2, horizon=16)
    coarse = random_action_joint_angles(spec, episodes=2, horizon=16, physics_rate=False)
    assert coarse.shape == (2, 16, 9) and np.all(np.isfinite(fine))
    substeps = fine.shape[1] // 16
    assert fine.shape == (2, 16 * substeps, 9) and substeps > 1
    # The same episodes: the physics trace ends each control period where the control-rate observation is.
    assert np.abs(fine[:, substeps - 1 :: substeps, :] - coarse).max() < 1e-9
    # The servos ramp their set points at the joint speed limit: the physics-rate trace moves, but at servo speed.
    dt = spec.control_period / substeps
    speed = np.abs(np.diff(fine, axis=1)) / dt
    assert speed.mean() > 0.05 and np.percentile(speed, 95) < 2 * math.pi / 3 * 1.1


def test_high_frequency_magnitudes_per_episode_in_radians() -> None:
    """The paper's measure on known signals: a sine of amplitude A in the top half of the bins gives A/2 (one
    positive-frequency rfft bin, |X| / N = A/2), a slow sine nothing; one value per episode."""
    t = np.arange(200)
    fast = 0.4 * np.sin(2 * np.pi * 80 * t / 200)  # bin 80 of 101: top half
    slow = 0.4 * np.sin(2 * np.pi * 3 * t / 200)  # bin 3: bottom half
    x = np.stack([np.stack([fast, fast], -1), np.stack([slow, slow], -1)])  # (2 episodes, 200, 2 joints)
    values = high_frequency_magnitudes(x)
    assert values.shape == (2,)
    assert values[0] == pytest.approx(0.2) and values[1] < 1e-9
    assert high_frequency_magnitudes(3 * x)[0] == pytest.approx(0.6)  # linear in the amplitude (rad)


def test_paper_fourier_measure_is_absolute_full_scale_physics_rate() -> None:
    from dexspec.schema.loader import load_spec

    spec = load_spec(REPO / "specs" / "valve_npg.yaml", ["action=position"])
    values = paper_fourier_measure(spec, episodes=2, horizon=8, seed=3)
    fine = random_action_joint_angles(spec, episodes=2, horizon=8, seed=3, physics_rate=True, scale=1.0)
    assert values.shape == (2,) and np.all(values > 0)
    assert values == pytest.approx(high_frequency_magnitudes(fine))


def test_every_mode_is_matched_to_the_smallest_full_scale_amplitude() -> None:
    """Issue 25: velocity mode's full-scale motion is below position's, so matching to position's capped velocity at
    scale 1.0 and left it 30% short. Matched to the smallest, every mode reaches the target with a scale <= 1."""
    from dexspec.schema.loader import load_spec
    from studies.metrics import MATCH_TOLERANCE, amplitude_note, random_action_vibration

    specs = {m: load_spec(REPO / "specs" / "valve_npg.yaml", [f"action={m}"]) for m in ("position", "velocity")}
    out = random_action_vibration(specs, episodes=2, horizon=8)
    target = out["_target_rms"]["value"]
    assert target == min(out[m]["full_scale_rms"] for m in specs)
    assert out["_target_rms"]["mode"] in specs
    for mode in specs:
        assert 0.0 < out[mode]["scale"] <= 1.0
        assert abs(out[mode]["achieved_rms"] - target) <= MATCH_TOLERANCE * target
        assert f"achieved RMS {out[mode]['achieved_rms']:.3f} rad (target {target:.3f})" in amplitude_note(out, mode)
        assert "MISSES" not in amplitude_note(out, mode)
        assert len(out[mode]["paper_fourier"]) == 2
    off = {"position": {**out["position"], "achieved_rms": 1.1 * target}, "_target_rms": out["_target_rms"]}
    assert "MISSES the target by 10.0%" in amplitude_note(off, "position")
