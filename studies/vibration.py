"""The paper's vibration metric for action modes (Design Choices, "Choices of Action Space").

"the sum of the magnitudes of the highest Fourier coefficients of sample trajectories (joint angles) induced by
random trajectories". Here: uniform random normalized actions, a new one every control period (the spec's rate) for
``horizon`` periods; per episode and joint, the mean-removed joint-angle trajectory is Fourier transformed (real FFT,
magnitudes divided by the number of samples) and the magnitudes of the highest ``top_fraction`` of the frequency bins
are summed; the vibration V is the mean of that sum over joints and episodes (radians; lower = fewer vibrations).

Vibrations happen inside a control period (the PD or torque transient after each new command), so by default the
trajectories are the task's physics-rate joint trace (``SimVectorTask.set_substep_recording``: the joint angles
after every physics step, e.g. 100 Hz for the 10 Hz valve with its 10 ms step). ``physics_rate=False`` uses the
control-rate observation instead, where i.i.d. random position targets look like white noise and the integrating
modes look smooth.

The paper plots a metric where higher means fewer vibrations; we plot ``smoothness = -log10(V)`` (higher is
smoother), the log because position and torque modes differ by orders of magnitude.
"""

from __future__ import annotations

import numpy as np


def high_frequency_magnitudes(trajectories: np.ndarray, top_fraction: float = 0.5) -> np.ndarray:
    """(episodes, T, joints) joint angles -> (episodes,): per episode, the mean over joints of the summed |FFT| / T
    of the highest ``top_fraction`` of the frequency bins (radians; a sine of amplitude A in that band gives A/2)."""
    x = np.asarray(trajectories, dtype=float)
    x = x - x.mean(axis=1, keepdims=True)
    spectrum = np.abs(np.fft.rfft(x, axis=1)) / x.shape[1]  # (episodes, bins, joints)
    bins = spectrum.shape[1]
    first = int(np.floor(bins * (1.0 - top_fraction)))
    first = min(max(first, 1), bins - 1)  # never the DC bin, always at least the Nyquist bin
    return spectrum[:, first:, :].sum(axis=1).mean(axis=1)


def high_frequency_magnitude(trajectories: np.ndarray, top_fraction: float = 0.5) -> float:
    """(episodes, T, joints) joint angles -> mean over episodes and joints of the summed top-band |FFT|."""
    return float(high_frequency_magnitudes(trajectories, top_fraction).mean())


def paper_fourier_measure(
    spec, episodes: int = 16, horizon: int = 40, seed: int = 1, top_fraction: float = 0.5
) -> np.ndarray:
    """The paper's vibration measure, read literally and absolute (no amplitude matching): (episodes,) radians.

    "the sum of the magnitudes of the highest Fourier coefficients of sample trajectories (joint angles) induced by
    random trajectories", read as: full-scale uniform random normalized actions U(-1, 1), a new one every control
    period for ``horizon`` periods; the physics-rate joint-angle trace of each episode and joint, its mean removed;
    real FFT magnitudes divided by the number of samples N; the highest-frequency ``top_fraction`` (half) of the
    bins summed (`high_frequency_magnitudes`); the mean of that sum over joints, one value per episode (so that two
    modes compare over episodes; higher = more vibration). A mode that moves more scores more: that is the paper's
    measure, and why the matched-amplitude rows stand beside it."""
    angles = random_action_joint_angles(spec, episodes, horizon, seed, physics_rate=True, scale=1.0)
    return high_frequency_magnitudes(angles, top_fraction)


def smoothness(vibration: float) -> float:
    """Higher is smoother (the paper's plotting convention)."""
    return float(-np.log10(max(vibration, 1e-12)))


def random_action_joint_angles(
    spec, episodes: int = 16, horizon: int = 200, seed: int = 0, physics_rate: bool = True, scale: float = 1.0
) -> np.ndarray:
    """Joint angles of the sim task under uniform random actions (one per control period): (episodes,
    horizon * frame_skip, joints) from the physics-rate trace, or (episodes, horizon, joints) at the control rate.

    ``scale`` shrinks the actions to U(-scale, scale): `matched_scale` uses it to give every action mode the same
    motion amplitude, so that a vibration comparison is not an amplitude comparison."""
    from dexspec.compile.sim_task import SimVectorTask

    task = SimVectorTask(spec, num_envs=episodes)
    try:
        joints = [i for i, name in enumerate(task.observation_names) if name.startswith("q/")]
        if not joints:
            raise ValueError(f"spec '{spec.name}' does not observe joint angles (observation term joint_angles)")
        if physics_rate:
            task.set_substep_recording(True)
        rng = np.random.default_rng(seed)
        task.reset(seed=seed)
        chunks = []
        for _ in range(horizon):
            step = task.step(scale * rng.uniform(-1.0, 1.0, size=(episodes, task.action_size)))
            chunks.append(step.info["joint_angles_substeps"] if physics_rate else step.observation[:, None, joints])
        return np.concatenate(chunks, axis=1)
    finally:
        task.close()


def rms_motion(angles: np.ndarray) -> np.ndarray:
    """(episodes, T, joints) -> (episodes,): RMS of the mean-removed joint angles (rad), the motion's amplitude."""
    x = np.asarray(angles, dtype=float)
    return np.sqrt(((x - x.mean(axis=1, keepdims=True)) ** 2).mean(axis=(1, 2)))


def high_band_share(angles: np.ndarray, dt: float, cutoff_hz: float = 2.0) -> np.ndarray:
    """(episodes, T, joints) sampled every ``dt`` s -> (episodes,): the share of the mean-removed joint-angle
    spectrum's energy above ``cutoff_hz``. Dimensionless, so two motions of different amplitude compare on shape."""
    x = np.asarray(angles, dtype=float)
    x = x - x.mean(axis=1, keepdims=True)
    power = np.abs(np.fft.rfft(x, axis=1)) ** 2  # (episodes, bins, joints)
    freqs = np.fft.rfftfreq(x.shape[1], dt)
    total = power[:, 1:, :].sum(axis=(1, 2))
    high = power[:, freqs > cutoff_hz, :].sum(axis=(1, 2))
    return np.divide(high, total, out=np.zeros_like(high), where=total > 0)


def jerk_rms(angles: np.ndarray, dt: float) -> np.ndarray:
    """(episodes, T, joints) -> (episodes,): RMS of the third finite difference of the joint angles / dt^3 (rad/s^3)."""
    x = np.asarray(angles, dtype=float)
    return np.sqrt((np.diff(x, n=3, axis=1) ** 2).mean(axis=(1, 2))) / dt**3


def peak_speed(x: np.ndarray, dt: float) -> np.ndarray:
    """(episodes, T[, joints]) -> (episodes,): the largest |finite-difference speed| of any joint or of the object."""
    v = np.abs(np.diff(np.asarray(x, dtype=float), axis=1)) / dt
    return v.reshape(v.shape[0], -1).max(axis=1)


def action_smoothness(actions: np.ndarray) -> np.ndarray:
    """(episodes, T, actions) normalized actions -> (episodes,): mean |a_t - a_(t-1)| (0 = constant commands)."""
    a = np.clip(np.asarray(actions, dtype=float), -1.0, 1.0)
    return np.abs(np.diff(a, axis=1)).mean(axis=(1, 2))


def induced_rms(spec, episodes: int = 16, horizon: int = 40, seed: int = 0, scale: float = 1.0) -> float:
    """The joint motion the random actions add (rad): `rms_motion` of the control-rate joint angles at ``scale`` minus
    those of the same episodes under zero actions, mean over episodes.

    Not `rms_motion` itself: a mode's zero-action trace moves too (position mode's servos travel from the reset pose
    to the centre of the action range, 0.227 rad RMS on valve_npg; the torque modes sag under gravity), so the
    total motion of position mode cannot be brought below 0.227 rad by any scale, while velocity mode at full scale
    moves 0.220 rad. The added motion is 0 at scale 0 for every mode, so any target between 0 and a mode's full-scale
    value is reachable."""
    zero = random_action_joint_angles(spec, episodes, horizon, seed, physics_rate=False, scale=0.0)
    angles = random_action_joint_angles(spec, episodes, horizon, seed, physics_rate=False, scale=scale)
    return float(rms_motion(angles - zero).mean())


def matched_scale(spec, target_rms: float, episodes: int = 16, horizon: int = 40, seed: int = 0) -> float:
    """The random-action scale in [0, 1] at which the random actions add joint motion of RMS ``target_rms``
    (`induced_rms`, bisected; the same random draws at every scale). Matching every mode to the smallest full-scale
    `induced_rms` among them keeps the target reachable; a target above what full-scale actions reach returns 1.0,
    which the caller sees as an achieved RMS below the target."""
    zero = random_action_joint_angles(spec, episodes, horizon, seed, physics_rate=False, scale=0.0)

    def amplitude(scale: float) -> float:
        angles = random_action_joint_angles(spec, episodes, horizon, seed, physics_rate=False, scale=scale)
        return float(rms_motion(angles - zero).mean())

    if amplitude(1.0) <= target_rms:
        return 1.0
    low, high = 0.0, 1.0
    for _ in range(12):  # 1/4096 of the scale: well below the episode-to-episode spread of the amplitude
        mid = 0.5 * (low + high)
        low, high = (mid, high) if amplitude(mid) < target_rms else (low, mid)
    return 0.5 * (low + high)
