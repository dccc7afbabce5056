"""The paper's vibration metric for action modes (Design Choices, "Choices of Action Space").

"the sum of the magnitudes of the highest Fourier coefficients of sample trajectories (joint angles) induced by
random trajectories". Here: uniform random normalized actions, a new one every control period (the spec's rate) for
``horizon`` periods; per episode and joint, the mean-removed joint-angle trajectory is Fourier transformed (real FFT,
magnitudes divided by the number of samples) and the magnitudes of the highest ``top_fraction`` of the frequency bins
are summed; the vibration V is the mean of that sum over joints and episodes (radians; lower = fewer vibrations).

Vibrations happen inside a control period (the PD or torque transient after each new command), so the joint angles
are sampled ``substeps`` times per control period: the task is compiled at ``substeps`` x the control rate and each
random action is held for ``substeps`` steps (the integrating modes use the control period as dt, so a held action
commands the same motion per spec period). ``substeps=1`` samples at the control rate only, where i.i.d. random
position targets look like white noise and the integrating modes look smooth.

The paper plots a metric where higher means fewer vibrations; we plot ``smoothness = -log10(V)`` (higher is
smoother), the log because position and torque modes differ by orders of magnitude.
"""

from __future__ import annotations

import numpy as np


def high_frequency_magnitude(trajectories: np.ndarray, top_fraction: float = 0.5) -> float:
    """(episodes, T, joints) joint angles -> mean over episodes and joints of the summed top-band |FFT|."""
    x = np.asarray(trajectories, dtype=float)
    x = x - x.mean(axis=1, keepdims=True)
    spectrum = np.abs(np.fft.rfft(x, axis=1)) / x.shape[1]  # (episodes, bins, joints)
    bins = spectrum.shape[1]
    first = int(np.floor(bins * (1.0 - top_fraction)))
    first = min(max(first, 1), bins - 1)  # never the DC bin, always at least the Nyquist bin
    return float(spectrum[:, first:, :].sum(axis=1).mean())


def smoothness(vibration: float) -> float:
    """Higher is smoother (the paper's plotting convention)."""
    return float(-np.log10(max(vibration, 1e-12)))


def random_action_joint_angles(spec, episodes: int = 16, horizon: int = 200, seed: int = 0,
                               substeps: int = 10) -> np.ndarray:
    """Joint angles (episodes, horizon * substeps, joints) of the sim task under uniform random actions, one new
    action per control period of ``spec``, sampled ``substeps`` times per period."""
    from ..compile import make_task

    fine = spec.model_copy(deep=True)
    fine.robot.control_rate = spec.robot.control_rate * substeps
    task = make_task(fine, num_envs=episodes)
    try:
        joints = [i for i, name in enumerate(task.observation_names) if name.startswith("q/")]
        if not joints:
            raise ValueError(f"spec '{spec.name}' does not observe joint angles (observation term joint_angles)")
        rng = np.random.default_rng(seed)
        task.reset(seed=seed)
        out = np.empty((episodes, horizon * substeps, len(joints)))
        for t in range(horizon * substeps):
            if t % substeps == 0:
                action = rng.uniform(-1.0, 1.0, size=(episodes, task.action_size))
            out[:, t, :] = task.step(action).observation[:, joints]
        return out
    finally:
        task.close()
