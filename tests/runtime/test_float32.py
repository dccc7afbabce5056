"""``algorithm.dtype: float32``: the learner in single precision gives the double-precision NPG step to within
float32 rounding, and a float32 run is a complete run (float32 checkpoints, deterministic resume, evaluation)."""

from __future__ import annotations

import copy
import csv
from pathlib import Path

import pytest
import torch
from torch.nn.utils import parameters_to_vector

from dexspec.runtime import npg
from dexspec.runtime.policy import GaussianMLPPolicy, ValueBaseline
from dexspec.runtime.trainer import train
from runtime.toy_task import PointReachTask

F64 = torch.float64


@pytest.mark.slow
def test_float32_npg_step_matches_float64_on_a_real_batch():
    """The same valve batch (150 x 40 steps, the 64x64 policy), the step computed in float32 and in float64.

    Measured (valve, box and door; the initial policy and a sharpened one, log std -2.5 and a random last layer;
    full and 10% Fisher), v0.1 claw: 1 - cosine <= 1e-10, step length within 6e-6, KL within 1.2e-5; on the
    faithful claw's batch the sharpened policy reaches 1 - cosine 1.1e-7: float32's rounding (eps 1.2e-7) amplified
    by 10 CG iterations on a worse-conditioned Fisher. The bounds below leave ~10x of margin over the worst measured
    case, and are far inside what changes learning (fvp_subsample=0.1 moves the step by 1 - cosine ~ 1e-2).
    """
    from conftest import SPECS

    from dexspec.launch.tasks import make_task
    from dexspec.runtime.sampler import collect
    from dexspec.schema.loader import load_spec

    spec = load_spec(SPECS / "valve_npg.yaml", [])
    task = make_task(spec, 150)
    torch.manual_seed(0)
    initial = GaussianMLPPolicy(task.observation_size, task.action_size, [64, 64], -0.5)
    ro = collect(task, initial, 150, 40, seed=1, deterministic=False, generator=torch.Generator().manual_seed(0))
    task.close()
    adv, _ = npg.gae(torch.from_numpy(ro.reward), torch.zeros(ro.reward.shape, dtype=F64), 0.995, 0.97)
    adv = (adv.reshape(-1) - adv.mean()) / adv.std()
    batch = npg.Batch(torch.from_numpy(ro.obs.reshape(6000, -1)), torch.from_numpy(ro.act.reshape(6000, -1)), adv)
    batch32 = npg.Batch(batch.obs.float(), batch.act.float(), batch.adv.float())
    sharpened = copy.deepcopy(initial)
    with torch.no_grad():
        sharpened.log_std.fill_(-2.5)
        torch.nn.init.normal_(sharpened.mean_net[-1].weight, std=0.5, generator=torch.Generator().manual_seed(3))

    def step(start: GaussianMLPPolicy, b: npg.Batch, fraction: float) -> tuple[torch.Tensor, float]:
        moved = copy.deepcopy(start)
        stats = npg.npg_update(moved, b, 0.1, 10, 1e-4, fvp_subsample=fraction, generator=torch.Generator())
        delta = parameters_to_vector(moved.parameters()).double() - parameters_to_vector(start.parameters()).double()
        return delta.detach(), stats.kl

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the trainer runs it (on a loaded machine, more threads only wait for each other)
    try:
        for policy in (initial, sharpened):
            for fraction in (1.0, 0.1):
                d64, kl64 = step(policy, batch, fraction)
                d32, kl32 = step(copy.deepcopy(policy).float(), batch32, fraction)
                assert 1 - float(d32 @ d64 / (d32.norm() * d64.norm())) < 1e-6
                assert abs(float(d32.norm() / d64.norm()) - 1) < 1e-3
                assert abs(kl32 / kl64 - 1) < 1e-3
    finally:
        torch.set_num_threads(threads)


def test_float32_networks_start_from_the_float64_weights():
    torch.manual_seed(4)
    p64, v64 = GaussianMLPPolicy(5, 2, [8, 8], -0.5), ValueBaseline(5, [8], 10, 1e-3)
    torch.manual_seed(4)
    p32 = GaussianMLPPolicy(5, 2, [8, 8], -0.5, dtype=torch.float32)
    v32 = ValueBaseline(5, [8], 10, 1e-3, dtype=torch.float32)
    for a, b in zip([*p32.parameters(), *v32.parameters()], [*p64.parameters(), *v64.parameters()], strict=True):
        assert a.dtype == torch.float32 and torch.equal(a, b.float())
    obs = torch.randn(3, 5, dtype=F64)  # the simulator's observations are float64
    assert p32.act(obs, torch.Generator().manual_seed(0), deterministic=False).dtype == torch.float32


def _rows(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


@pytest.mark.slow
def test_a_float32_run_checkpoints_in_float32_and_resumes_identically(tmp_path, toy_spec):
    from dexspec.core.task import TaskError
    from dexspec.runtime.evaluate import open_run

    spec = toy_spec.model_copy(update={"algorithm": toy_spec.algorithm.model_copy(update={"dtype": "float32"})})

    class FailingAfter(PointReachTask):
        def __init__(self, num_envs: int, fail_at: int):
            super().__init__(num_envs)
            self.fail_at, self.steps = fail_at, 0

        def step(self, action):
            self.steps += 1
            if self.steps == self.fail_at:
                raise TaskError("the robot stopped")
            return super().step(action)

    full = tmp_path / "full"
    summary = train(spec, full, (lambda s, n, t=PointReachTask(64): t), quiet=True)
    assert summary["finished"]
    state = torch.load(full / "checkpoints" / "latest.pt", weights_only=True)
    assert {v.dtype for v in state["policy"].values()} == {torch.float32}
    assert {v.dtype for v in state["baseline"].values()} == {torch.float32}
    assert open_run(full).policy.dtype == torch.float32  # `dexspec eval` acts as the run trained

    part = tmp_path / "part"
    fail_at = spec.algorithm.horizon * (1 + 5 + 2) + 3  # chance level, 5 iterations, 2 evaluations, then mid-rollout
    with pytest.raises(TaskError):
        train(spec, part, (lambda s, n, t=FailingAfter(64, fail_at): t), quiet=True)
    train(spec, part, (lambda s, n, t=PointReachTask(64): t), resume=True, quiet=True)
    assert _rows(part) == _rows(full)
    train(toy_spec, tmp_path / "f64", (lambda s, n, t=PointReachTask(64): t), quiet=True)
    assert _rows(full) != _rows(tmp_path / "f64")  # float32 is its own run, not a no-op
