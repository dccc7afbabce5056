"""A local parallel sweep never runs more simulation threads than the process may use cores; the user's choice wins."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SPECS

from dexspec.core import resources
from dexspec.core.resources import sweep_plan
from dexspec.launch import hydra_app
from dexspec.schema.loader import load_spec


@pytest.mark.parametrize(
    ("jobs", "cores", "n_jobs", "threads", "expected"),
    [
        (3, 2, None, None, (2, 1)),  # this machine: two 1-thread jobs at a time, not three 2-thread ones
        (1, 2, None, None, (1, 2)),
        (3, 16, None, None, (3, 5)),
        (4, 2, None, 2, (1, 2)),  # the spec fixed sim.threads=2: one job at a time
        (3, 2, 3, None, (3, 1)),  # the user fixed n_jobs: kept (threads never below 1)
    ],
)
def test_sweep_plan_keeps_jobs_times_threads_within_the_cores(jobs, cores, n_jobs, threads, expected):
    assert sweep_plan(jobs, cores, n_jobs, threads) == expected


def test_a_joblib_sweep_on_two_cores_gets_two_jobs_of_one_thread(monkeypatch):
    monkeypatch.setattr(resources, "available_cores", lambda: 2)
    specs = [load_spec(SPECS / "valve_npg.yaml", [f"reward={r}"]) for r in ("r1", "r2", "r3")]
    threads, extra = hydra_app.sweep_resources(["reward=r1,r2,r3", "hydra/launcher=joblib"], specs)
    assert (threads, extra) == (1, ["hydra.launcher.n_jobs=2"])
    # the user's n_jobs is theirs; the threads follow it
    threads, extra = hydra_app.sweep_resources(["hydra/launcher=joblib", "hydra.launcher.n_jobs=1"], specs)
    assert (threads, extra) == (2, [])
    # a sequential (basic) launcher is left alone: each job gets every core
    assert hydra_app.sweep_resources(["reward=r1,r2,r3"], specs) == (None, [])


def test_the_simulator_uses_every_core_the_process_may_use_and_threads_never_change_results(monkeypatch):
    from dexspec.compile.sim_task import SimVectorTask

    spec = load_spec(SPECS / "valve_npg.yaml", [])
    monkeypatch.setattr(resources.os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    assert SimVectorTask(spec, 4).num_threads == 3
    assert SimVectorTask(load_spec(SPECS / "valve_npg.yaml", ["+sim.threads=1"]), 4).num_threads == 1
    observations = []
    for threads in (1, 2):
        task = SimVectorTask(spec, 6, num_threads=threads)
        obs = [task.reset(seed=5)]
        rng = np.random.default_rng(0)
        for _ in range(5):
            obs.append(task.step(rng.uniform(-1, 1, (6, task.action_size))).observation)
        observations.append(np.stack(obs))
    assert np.array_equal(observations[0], observations[1])
