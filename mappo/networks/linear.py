"""`Linear`: `nn.Linear` whose weight gradient is computed in the layout MKL is fast at on CPU.

The networks' first layers see tall, narrow inputs: a row per teammate and opponent of every
player of every step (72,600 rows for the opponents in a laptop_11v11 minibatch) with 8 to 15
features. For `y = x Wᵀ + b` with x `[n, i]`, autograd's weight gradient is `gᵀ x`
(g `[n, o]`), which MKL computes as a product of a transposed `[o, n]` operand; for n ≫ i it
runs several times slower than the same numbers computed as `(xᵀ g)ᵀ`. Forward and backward
of one layer, one core (`python benchmarks/linear_backward.py`):

    policy opponents layer 1, 72,600 x 8 -> 64 (laptop_11v11):  nn.Linear 26.6 ms  Linear 7.4 ms
    critic players layer 1, 6,600 x 10 -> 64:                   nn.Linear 1.29 ms   Linear 0.72 ms

For inputs of 64 features or more the default is as fast or faster (0.7-1.05x), so `Linear`
takes the other product only for narrow inputs (`NARROW_INPUT`), only on CPU tensors that
need gradients; inference, CUDA and wide layers call `F.linear` as before. It is `nn.Linear`
(same parameters, `state_dict` and initialisation), and the gradients are the same products
summed in another order (equal up to float rounding).
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

NARROW_INPUT = 16  # in_features up to this take the `(xᵀ g)ᵀ` weight gradient


class Linear(nn.Linear):
    """`nn.Linear` with a faster backward on CPU for narrow inputs (see the module docstring)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if (
            self.in_features > NARROW_INPUT
            or self.bias is None
            or x.device.type != "cpu"
            or not torch.is_grad_enabled()
        ):
            return F.linear(x, self.weight, self.bias)
        if x.dim() == 2:
            return _TallLinear.apply(x, self.weight, self.bias)
        y = _TallLinear.apply(x.reshape(-1, self.in_features), self.weight, self.bias)
        return y.reshape(*x.shape[:-1], self.out_features)


class _TallLinear(torch.autograd.Function):
    """y = x Wᵀ + b for x `[n, i]`, with the weight gradient as `(xᵀ g)ᵀ`."""

    @staticmethod
    def forward(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
        return torch.addmm(bias, x, weight.t())

    @staticmethod
    def setup_context(ctx: Any, inputs: tuple[torch.Tensor, ...], output: torch.Tensor) -> None:
        x, weight, _ = inputs
        ctx.save_for_backward(x, weight)

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor | None, ...]:
        x, weight = ctx.saved_tensors
        need_x, need_weight, need_bias = ctx.needs_input_grad
        return (
            grad @ weight if need_x else None,
            (x.t() @ grad).t() if need_weight else None,
            grad.sum(dim=0) if need_bias else None,
        )
