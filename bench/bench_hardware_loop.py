"""Control-loop timing of the hardware task against the in-process Protocol 2.0 emulator.

For each control rate (10 Hz and 40 Hz by default) the script builds the valve spec on the hardware backend with
``hardware.port: emulator://<plant>``, runs one scripted reset and N policy steps of random actions, and reports
the loop's achieved rate, jitter percentiles (|tick interval - period|) and failed bus transactions. The baseline in
the same process is a bare `LoopTimer` with no bus traffic, so the bus's share of the jitter is visible even on a
loaded machine.

    python bench/bench_hardware_loop.py [--steps 200] [--plant mujoco|first_order] [--rates 10 40]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from dexspec.hardware.driver.safety import SafetyStop
from dexspec.hardware.driver.task import HardwareTask
from dexspec.hardware.driver.timing import LoopTimer
from dexspec.schema.loader import load_spec

SPEC = Path(__file__).resolve().parents[1] / "specs" / "valve_npg.yaml"


def bare_loop(rate: float, steps: int) -> dict[str, float]:
    timer = LoopTimer(1.0 / rate)
    for _ in range(steps):
        timer.wait()
    return timer.stats()


def hardware_loop(rate: float, steps: int, plant: str) -> dict[str, float]:
    spec = load_spec(SPEC, ["backend=hardware", f"+hardware.port='emulator://{plant}'", f"robot.control_rate={rate}"])
    task = HardwareTask(spec)
    rng = np.random.default_rng(0)
    done = 0
    stopped = ""
    try:
        task.reset(seed=0)
        task.timer.intervals.clear()  # measure the episode, not the reset's moves
        task.timer.overruns = 0
        for _ in range(steps):
            task.step(rng.uniform(-1, 1, size=task.action_size))
            done += 1
    except SafetyStop as stop:  # on an overloaded host the watchdog may fire: that is a result too
        stopped = str(stop)
    finally:
        stats = task.timer.stats()
        stats["failed_transactions"] = float(task.bus.failures)
        stats["steps"] = float(done)
        task.close()
    if stopped:
        print(f"  {rate:g} Hz: safety stop after {done} steps: {stopped}")
    return stats


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--plant", default="mujoco", choices=["mujoco", "first_order"])
    ap.add_argument("--rates", type=float, nargs="+", default=[10.0, 40.0])
    args = ap.parse_args()
    results = {}
    for rate in args.rates:
        base = bare_loop(rate, args.steps)
        hw = hardware_loop(rate, args.steps, args.plant)
        results[f"{rate:g}Hz"] = {"bare": base, "hardware": hw}
        print(
            f"{rate:5g} Hz  bare: {base['achieved_hz']:.3f} Hz, p99 jitter {base['jitter_p99_ms']:.3f} ms | "
            f"hardware ({args.plant}): {hw['achieved_hz']:.3f} Hz, p50 {hw['jitter_p50_ms']:.3f} ms, "
            f"p99 {hw['jitter_p99_ms']:.3f} ms, max {hw['jitter_max_ms']:.3f} ms, overruns {hw['overruns']:.0f}, "
            f"failed transactions {hw['failed_transactions']:.0f} in {hw['steps']:.0f} steps"
        )
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
