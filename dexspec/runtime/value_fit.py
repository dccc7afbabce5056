"""The baseline refit's minibatch steps with the MLP's gradient written out by hand: the same numbers as autograd.

Why: the refit is ~190 minibatch steps an iteration on a 64x64 MLP (valve_npg: 6000 states, batch 64, 2 epochs), each
a few microseconds of arithmetic buried under autograd's per-step cost (building the graph, the engine's dispatch,
``nn.Module.__call__`` per layer), ~15% of a training iteration. Here a step is its ~20 tensor ops, under
``torch.no_grad``, and nothing else.

Same result, bit for bit: every op is the one autograd's backward formulas call, on the same operands in the same
order (``tools/autograd/derivatives.yaml``): the mean squared error's gradient ``(1/B) * (2 * (pred - target))``
(MeanBackward, PowBackward), ``nn.Linear`` = ``addmm(b, x, W.t())`` with ``dW = g.t().mm(x)`` (``W.t()`` is a
transposed view, so ``mm_mat2_backward`` takes that branch), ``dx = g.mm(W)``, ``db = g.sum(0)`` (the bias' expand),
``tanh_backward(g, y)``. The test ``tests/runtime/test_value_fit.py`` checks equality against the autograd path;
`layers_of` declines any network that is not the Linear/Tanh stack of `dexspec.runtime.policy.mlp`, and the caller
uses autograd for it and for any optimizer other than `dexspec.runtime.adam.FlatAdam`.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional


def layers_of(net: nn.Module) -> list[nn.Linear] | None:
    """The Linear layers of a ``Linear, Tanh, Linear, ..., Linear`` stack, or None for any other network."""
    if not isinstance(net, nn.Sequential) or len(net) % 2 == 0:
        return None
    modules = list(net)
    linears = modules[0::2]
    if not all(type(m) is nn.Linear and m.bias is not None for m in linears):
        return None
    if not all(type(m) is nn.Tanh for m in modules[1::2]):
        return None
    return linears  # type: ignore[return-value]  # checked just above


@torch.no_grad()
def step_gradients(layers: list[nn.Linear], x: torch.Tensor, target: torch.Tensor) -> None:
    """Write into the layers' ``.grad`` (allocated, as `FlatAdam` keeps them) the gradient of
    ``mean((net(x).squeeze(-1) - target)**2)``: what ``zero_grad(); loss.backward()`` leaves there.

    Written, not accumulated: ``0 + g`` and ``g`` differ only where ``g`` is ``-0.0``, and Adam erases that sign
    (``m.lerp_(g, w)`` from ``m = +0`` gives ``+0`` for either zero, ``g * g`` is ``+0``), so parameters and optimizer
    state are the same bits, and no zero_grad pass is needed.
    """
    activations = [x]  # the input of each layer: x, then the tanh outputs
    h = x
    for i, layer in enumerate(layers):
        h = functional.linear(h, layer.weight, layer.bias)
        if i < len(layers) - 1:
            h = torch.tanh(h)
            activations.append(h)
    # MeanBackward's (1 / B) times PowBackward's 2 * diff: one rounding, the same either way round
    grad = (2.0 * (h.squeeze(-1) - target)).mul_(1.0 / target.numel()).unsqueeze(-1)
    for i in range(len(layers) - 1, -1, -1):
        layer, inputs = layers[i], activations[i]
        assert layer.weight.grad is not None and layer.bias.grad is not None  # `FlatAdam` allocated them
        torch.mm(grad.t(), inputs, out=layer.weight.grad)
        torch.sum(grad, 0, out=layer.bias.grad)
        if i > 0:
            grad = torch.ops.aten.tanh_backward(grad.mm(layer.weight), inputs)
