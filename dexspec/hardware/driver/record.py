"""Kinesthetic demonstrations (paper, Sec. V): a person moves the limp fingers, we record at the control rate.

Per demo: the scripted reset puts fingers and object at the start, finger torque goes off, and the operator starts
and stops the recording (Enter on the keyboard; a scripted operator in tests). Joint angles and object angle are
read every control tick; actions are reconstructed as the normalized action that would have commanded the next
recorded pose in the spec's action mode, and observations/rewards come from the same term functions as training,
so the file is exactly what DAPG expects (``dexspec.demos.format.write_demos``).
"""

from __future__ import annotations

import queue
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from dexspec.core.actions import ACCEL_TIME
from dexspec.core.terms import BatchState
from dexspec.demos.format import DemoEpisode, write_demos
from dexspec.hardware.driver.reset import errors_until_ok, read_until_ok
from dexspec.hardware.driver.task import HardwareTask

if TYPE_CHECKING:
    from dexspec.schema import Spec


class Operator(Protocol):
    def wait_start(self, index: int, total: int) -> bool:
        """Block until the person starts demo ``index``; False means stop recording."""
        ...

    def should_stop(self, index: int, step: int) -> bool:
        """Polled every control tick while recording."""
        ...


class KeyboardOperator:
    """Enter starts a demo, Enter stops it; ``q`` + Enter quits. Reads stdin on a thread so ticks never block."""

    def __init__(self, stream=None, out=None):
        self._lines: queue.Queue[str] = queue.Queue()
        self._out = out or sys.stderr
        stream = stream or sys.stdin
        threading.Thread(target=lambda: [self._lines.put(line) for line in stream], daemon=True).start()

    def wait_start(self, index: int, total: int) -> bool:
        print(
            f"demo {index + 1}/{total}: press Enter to reset the robot and record (q + Enter to quit).",
            file=self._out,
            flush=True,
        )
        line = self._lines.get()
        if line.strip().lower().startswith("q"):
            return False
        print(
            "resetting; once the fingers go limp, move them. Press Enter to stop recording.", file=self._out, flush=True
        )
        return True

    def should_stop(self, index: int, step: int) -> bool:
        try:
            self._lines.get_nowait()
            return True
        except queue.Empty:
            return False


class ScriptedOperator:
    """Starts every demo at once and stops it after ``steps`` ticks (tests, unattended replays)."""

    def __init__(self, steps: int):
        self.steps = steps

    def wait_start(self, index: int, total: int) -> bool:
        return True

    def should_stop(self, index: int, step: int) -> bool:
        return step + 1 >= self.steps


def actions_from_poses(task: HardwareTask, q: np.ndarray) -> np.ndarray:
    """(T+1, n) recorded poses -> (T, n) normalized actions whose command is the next pose, per action mode."""
    m = task.core.mapper
    dt = task.control_period
    if m.mode == "position":
        a = 2.0 * (q[1:] - m.low) / (m.high - m.low) - 1.0
    elif m.mode == "velocity":
        a = (q[1:] - q[:-1]) / (m.scale * dt * m.max_velocity)
    elif m.mode == "acceleration":
        v = np.diff(q, axis=0) / dt
        dv = np.diff(np.vstack([np.zeros((1, q.shape[1])), v]), axis=0)
        a = dv / (m.scale * dt / ACCEL_TIME * m.max_velocity)
    else:
        raise ValueError(f"kinesthetic demos need a position-like action mode, not '{m.mode}'")
    return np.clip(a, -1.0, 1.0)


def record_episode(task: HardwareTask, index: int, operator: Operator, max_steps: int) -> DemoEpisode:
    """One demo on the robot: reset, torque off, record until the operator stops; returns a DemoEpisode."""
    bus, safety = task.bus, task.safety
    task.reset(seed=task.spec.seed * 1000 + index)
    bus.set_torque(bus.ids, False)
    task.timer.restart()
    readings = [read_until_ok(bus, safety)]
    for step in range(max_steps):
        task.timer.wait()
        r = read_until_ok(bus, safety)
        safety.check(r, errors_until_ok(bus, safety))  # temperatures and error bits still stop a demo
        readings.append(r)
        if operator.should_stop(index, step):
            break
    safety.sync_to(readings[-1].positions)  # the next torque-on starts from where the person left the fingers
    q = np.array([r.positions for r in readings])
    v = np.array([r.velocities for r in readings])
    ang = np.array([r.object_angle for r in readings])
    actions = actions_from_poses(task, q)
    T = len(actions)
    prev = np.vstack([np.zeros((1, actions.shape[1])), actions[:-1]])
    obs, rewards, signals = [], np.zeros(T), np.zeros(T)
    for t in range(T):
        state = BatchState(
            qpos=q[t][None],
            qvel=v[t][None],
            object_angle=ang[t : t + 1],
            object_initial=ang[:1],
            goal=task.core.ctx.goal,
            last_action=prev[t][None],
        )
        obs.append(task.core.observe(state)[0])
        after = BatchState(
            qpos=q[t + 1][None],
            qvel=v[t + 1][None],
            object_angle=ang[t + 1 : t + 2],
            object_initial=ang[:1],
            goal=task.core.ctx.goal,
            last_action=actions[t][None],
        )
        rewards[t] = task.core.terms.rewards(after, actions[t][None]).sum()
        signals[t] = task.core.terms.signal(after)[0]
    success = bool(task.episode_success(signals[:, None])[0])
    return DemoEpisode(
        np.array(obs),
        actions,
        rewards,
        success,
        info={"object_angle_start": float(ang[0]), "object_angle_end": float(ang[-1])},
    )


def record_demos(
    spec: Spec,
    n: int,
    out: str | Path,
    operator: Operator | None = None,
    task: HardwareTask | None = None,
    max_steps: int | None = None,
) -> list[DemoEpisode]:
    """Record up to ``n`` demos into ``out`` (MCAP); returns the episodes. Torque is off when it returns."""
    own = task is None
    task = task or HardwareTask(spec)
    operator = operator or KeyboardOperator()
    max_steps = max_steps or spec.algorithm.horizon
    episodes: list[DemoEpisode] = []
    try:
        for i in range(n):
            if not operator.wait_start(i, n):
                break
            episodes.append(record_episode(task, i, operator, max_steps))
            # keep what has been recorded so far: a later fault must not lose the demos already taken
            write_demos(Path(out), spec, episodes, source="kinesthetic")
    finally:
        task.bus.torque_off_all()
        if own:
            task.close()
    return episodes


def record_demos_interactive(spec: Spec, n: int, out: str | Path) -> int:
    """`dexspec demos record`: keyboard operator, demos of up to 3 horizons each; returns how many were written."""
    episodes = record_demos(spec, n, out, operator=KeyboardOperator(), max_steps=3 * spec.algorithm.horizon)
    return len(episodes)
