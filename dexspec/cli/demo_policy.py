"""`dexspec demos generate --policy RUN`: a trained run's deterministic policy as the demonstrator.

Here, in the CLI layer, because it joins the runtime (torch, the run folder's validated checkpoint loader) and the
simulation (the spec's observation/action layout); `dexspec.demos.generate` imports neither torch nor the runtime
and only receives the batched ``reset``/``act`` object built here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dexspec.runtime.run_folder import RunFolderError
from dexspec.schema import Spec

if TYPE_CHECKING:
    from dexspec.runtime.policy import GaussianMLPPolicy


@dataclass
class PolicyDemonstrator:
    """The run's policy mean action for a batch of observations: what `generate_demos` drives like a scripted
    controller (executed with the same Gaussian execution noise; the clean mean is the recorded label)."""

    policy: GaussianMLPPolicy
    description: str  # run, checkpoint and the commit that trained it, for the demo file's ``source``

    def reset(self, seed: int) -> None:
        """A deterministic policy keeps no episode state."""

    def act(self, observation: np.ndarray, t: int) -> np.ndarray:
        import torch

        obs = torch.from_numpy(np.asarray(observation, dtype=np.float64))
        return self.policy.act(obs, None, True).double().numpy()


def _trained_commit(run_dir: Path) -> str:
    """The code commit the run trained with, from its summary.json (untrusted: anything odd reads as unknown)."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
        commit = summary["code_version"]["git_commit"]
    except (OSError, ValueError, KeyError, TypeError):
        return "unknown"
    return commit[:12] if isinstance(commit, str) and commit else "unknown"


def _layout_difference(run_spec: Spec, spec: Spec) -> str | None:
    """Which of the observation or action layout differs between the two specs' tasks (None: they match)."""
    from dexspec.compile.export import policy_layout

    ours, theirs = policy_layout(run_spec), policy_layout(spec)
    for part in ("observation", "action"):
        if ours[part] != theirs[part]:
            if ours[part]["size"] != theirs[part]["size"]:
                return f"{part} size {theirs[part]['size']}, the policy's {ours[part]['size']}"
            return f"{part} layout ({part} terms, joints, ranges or mode) differs"
    return None


def policy_demonstrator(run_dir: Path, checkpoint: str, spec: Spec, spec_source: str) -> PolicyDemonstrator:
    """The run's policy from ``checkpoints/CHECKPOINT.pt``, loaded by the runtime's validated (weights-only) loader
    under the run's own spec.yaml (checked against the checkpoint's spec_sha256), refused in one line
    (RunFolderError) unless ``spec``'s task has the observation and action layout the policy was trained on.

    The demo spec may differ otherwise (a DAPG spec, a longer horizon, a looser success threshold): demos are
    (observation, action) pairs, so only the layout has to match."""
    from dexspec.runtime.evaluate import open_run

    loaded = open_run(run_dir, checkpoint=checkpoint)
    difference = _layout_difference(loaded.spec, spec)
    if difference is not None:
        raise RunFolderError(
            f"{spec_source}: not the observation/action layout {run_dir} was trained on ({difference}); "
            "generate with a spec of the same robot, observation terms and action mode"
        )
    commit = _trained_commit(run_dir)
    return PolicyDemonstrator(loaded.policy, f"policy {run_dir} (checkpoint {checkpoint}, trained at commit {commit})")
