"""The spec's training sections: the learner (``algorithm``: NPG, DAPG, behaviour cloning) and the evaluation that
decides "trained" (rollouts, the Wilson-bound confirmation, the hold, the chance level). Re-exported by
`dexspec.schema.models`, where the whole spec is assembled."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import (
    Field,
    SerializerFunctionWrapHandler,
    field_validator,
    model_serializer,
    model_validator,
)

from dexspec.schema.base import StrictModel
from dexspec.schema.units import Angle

UnitInterval = Annotated[float, Field(ge=0, le=1)]
PositiveFloat = Annotated[float, Field(gt=0)]

# ---------------------------------------------------------------- algorithm


class PolicyNet(StrictModel):
    hidden_sizes: list[Annotated[int, Field(gt=0)]] = Field(default_factory=lambda: [64, 64])
    init_log_std: float = Field(default=-0.5, le=2.0, ge=-10.0)
    min_log_std: float = Field(default=-3.0, description="floor of the learned log std")


class ValueNet(StrictModel):
    hidden_sizes: list[Annotated[int, Field(gt=0)]] = Field(default_factory=lambda: [64, 64])
    epochs: int = Field(default=2, ge=1)
    lr: PositiveFloat = 1e-3
    batch_size: int = Field(default=64, ge=1)


class Dapg(StrictModel):
    demos: str | None = Field(default=None, description="MCAP demo file, relative to the spec file")
    bc_epochs: int = Field(default=5, ge=0, description="behaviour-cloning epochs on the demos before NPG")
    bc_lr: PositiveFloat = 1e-3
    bc_batch_size: int = Field(default=32, ge=1)
    lambda0: float = Field(default=0.1, ge=0, description="initial weight of the demo term")
    lambda1: float = Field(default=0.95, ge=0, le=1, description="per-iteration decay of the demo weight")
    weight: Literal["paper", "no_max_adv"] = Field(
        default="paper", description="paper: lambda0*lambda1^k*max A; no_max_adv: lambda0*lambda1^k (reference code)"
    )
    bc_log_std: Literal["residual", "init"] = Field(
        default="residual",
        description="after BC, log std from the demo residual spread, or keep algorithm.policy's initial",
    )


#: Measured default (docs/speed.md): the NPG step from 10% of the states is within 9 deg (cosine >= 0.988)
#: of the full batch's on valve, box and door, at a tenth of the CG cost (TRPO's reference choice).
FVP_SUBSAMPLE = 0.1


class Algorithm(StrictModel):
    name: Literal["npg", "dapg", "bc"] = "npg"
    policy: PolicyNet = Field(default_factory=PolicyNet)
    value: ValueNet = Field(default_factory=ValueNet)
    gamma: float = Field(default=0.995, gt=0, le=1, description="discount factor")
    gae_lambda: float = Field(default=0.97, ge=0, le=1, description="GAE lambda of the advantage estimate")
    step_size: PositiveFloat = Field(default=0.05, description="normalized NPG step: KL budget delta")
    cg_iters: int = Field(default=10, ge=1, description="conjugate-gradient iterations of the natural gradient")
    cg_damping: float = Field(default=1e-4, ge=0, description="damping added to the Fisher matrix in CG")
    fvp_subsample: float = Field(
        default=FVP_SUBSAMPLE,
        gt=0,
        le=1,
        description="fraction of the batch's states the CG Fisher products use (1: all)",
    )
    dtype: Literal["float64", "float32"] = Field(
        default="float64",
        description="precision of the learner (policy, value, advantages, NPG, baseline fit); the simulator stays "
        "float64. float32: the same NPG step to 1e-6 in cosine (tests/runtime/test_float32.py), ~2x cheaper "
        "learner arithmetic; rollouts diverge chaotically, so the metrics are a different run's, not rounded copies",
    )
    trajectories_per_iter: int = Field(default=150, ge=1, description="episodes sampled per NPG iteration")
    horizon: int = Field(default=40, ge=1, description="control steps per episode")
    iterations: int = Field(default=100, ge=0, description="NPG/DAPG iterations")
    dapg: Dapg = Field(default_factory=Dapg)

    @model_serializer(mode="wrap")
    def _omit_default_dtype(self, handler: SerializerFunctionWrapHandler) -> dict:
        """``dtype`` is left out of the resolved spec while it is float64, so the spec (and spec_sha256) of every
        run from before the field existed stays what it was, and those runs still resume and evaluate."""
        data = handler(self)
        if data.get("dtype") == "float64":
            data.pop("dtype")
        return data


class Hold(StrictModel):
    threshold: Angle | None = Field(
        default=None,
        description="goal tolerance held at the end: |d_theta| below it (default 0.1 rad, ROBEL's), or for an "
        "any_above criterion the opening above it (default: the success threshold)",
    )
    fraction: UnitInterval = Field(default=0.2, description="share of the episode, at its end, the hold is judged over")


WILSON_Z = 1.959963984540054  # the 95% normal quantile of the confirmation's Wilson interval


class Evaluation(StrictModel):
    rollouts: int = Field(
        default=10, ge=1, description="evaluation episodes each time; the success rate is measured on them"
    )
    every: int = Field(default=1, ge=1, description="evaluate every N iterations")
    deterministic: bool = True
    patience: int = Field(default=0, ge=0, description="iterations to keep training after 'trained'")
    stop_when_trained: bool = True
    hold: Hold = Field(default_factory=Hold)
    confirm: UnitInterval = Field(
        default=0.9, description="'trained' = Wilson 95% lower bound of the confirmation success rate reaches this"
    )
    confirm_rollouts: int = Field(
        default=100,
        ge=1,
        description="fresh rollouts of the confirmation run at each pass of the evaluation (robot time)",
    )
    chance: bool | Literal["auto"] = Field(
        default="auto",
        description="before training, the random-action and the initial policy under the confirmation protocol "
        "(2 x confirm_rollouts episodes); false: only a random-return baseline of min(trajectories_per_iter, 50); "
        "auto: true in simulation, false on hardware (robot time is opt-in)",
    )
    stop_on: Literal["trained", "hold"] = Field(
        default="trained",
        description="stop_when_trained stops at the confirmed paper criterion, or at the confirmed hold",
    )

    @field_validator("chance", mode="before")
    @classmethod
    def _on_off(cls, value: object) -> object:
        # the words people write for a switch; YAML 1.2 (OmegaConf) keeps on/off as strings
        words = {"on": True, "off": False, "auto": "auto"}
        if isinstance(value, str):
            if value.lower() not in words:
                raise ValueError(f"expected auto, on (true) or off (false), got '{value}'")
            return words[value.lower()]
        return value

    @model_validator(mode="after")
    def _confirmable(self) -> Evaluation:
        # With n successes out of n the Wilson lower bound is n / (n + z^2): below the threshold, no run can be trained.
        n, z2 = self.confirm_rollouts, WILSON_Z**2
        if self.confirm > 0 and n / (n + z2) < self.confirm:
            need = int(-(-self.confirm * z2 // (1 - self.confirm))) if self.confirm < 1 else None
            hint = f"at least {need}" if need else "a confirm below 1"
            raise ValueError(
                f"confirm_rollouts: {n} rollouts can never confirm a success rate of {self.confirm} "
                f"(Wilson 95% lower bound at {n}/{n} is {n / (n + z2):.3f}); expected {hint}"
            )
        return self
