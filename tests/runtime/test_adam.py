"""The baseline's flat Adam: the same numbers as torch.optim.Adam, and no torch._dynamo import at start-up."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import torch

from dexspec.runtime.adam import FlatAdam
from dexspec.runtime.policy import ValueBaseline


def _fit_with(optimizer_factory, steps: int = 60) -> ValueBaseline:
    torch.manual_seed(3)
    baseline = ValueBaseline(obs_dim=7, hidden_sizes=[16, 8], horizon=10, lr=3e-3)
    baseline.optimizer = optimizer_factory(baseline)
    obs, t = torch.randn(200, 7, dtype=torch.float64), torch.arange(10).repeat_interleave(20)
    returns = torch.randn(200, dtype=torch.float64) * 30
    baseline.fit(obs, t, returns, epochs=steps // 4, batch_size=50, generator=torch.Generator().manual_seed(1))
    return baseline


@pytest.mark.slow
def test_flat_adam_fit_is_bit_identical_to_torch_adam():
    ours = _fit_with(lambda b: FlatAdam(list(b.net.parameters()), lr=3e-3))
    torch_ref = _fit_with(lambda b: torch.optim.Adam(b.net.parameters(), lr=3e-3, foreach=False))
    for a, b in zip(ours.net.parameters(), torch_ref.net.parameters(), strict=True):
        assert torch.equal(a, b)


def test_flat_adam_state_resumes_in_torch_layout():
    """A checkpoint's optimizer state (torch.optim.Adam layout) loads into FlatAdam and training continues alike."""
    torch_ref = _fit_with(lambda b: torch.optim.Adam(b.net.parameters(), lr=3e-3, foreach=False), steps=20)
    resumed = copy.deepcopy(torch_ref)
    resumed.optimizer = FlatAdam(list(resumed.net.parameters()), lr=3e-3)
    resumed.optimizer.load_state_dict(torch_ref.optimizer.state_dict())
    again = FlatAdam(list(copy.deepcopy(resumed).net.parameters()), lr=3e-3)
    again.load_state_dict(resumed.optimizer.state_dict())
    assert again.steps == resumed.optimizer.steps > 0
    assert torch.equal(again.exp_avg_sq, resumed.optimizer.exp_avg_sq)
    obs, t, ret = torch.randn(40, 7, dtype=torch.float64), torch.zeros(40, dtype=torch.long), torch.ones(40)
    for b in (torch_ref, resumed):
        b.fit(obs, t, ret.double(), epochs=2, batch_size=10, generator=torch.Generator().manual_seed(5))
    for a, b in zip(resumed.net.parameters(), torch_ref.net.parameters(), strict=True):
        assert torch.equal(a, b)


@pytest.mark.slow
def test_the_runtime_networks_do_not_import_torch_dynamo():
    """torch.optim's first optimizer imports torch._dynamo (seconds of start-up); the runtime's networks must not."""
    code = (
        "import sys, torch\n"
        "from dexspec.runtime.policy import GaussianMLPPolicy, ValueBaseline\n"
        "from dexspec.runtime import npg\n"
        "p = GaussianMLPPolicy(5, 2, [8], -0.5); b = ValueBaseline(5, [8], 10, 1e-3)\n"
        "d = npg.Demos(torch.randn(9, 5, dtype=torch.float64), torch.randn(9, 2, dtype=torch.float64))\n"
        "npg.behaviour_clone(p, d, 1, 1e-3, 4, torch.Generator().manual_seed(0))\n"
        "print('torch._dynamo' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
