"""`mappo.networks.linear.Linear`: nn.Linear's function, parameters and gradients, any shape."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from mappo.networks.linear import NARROW_INPUT, Linear


def twins(in_size: int, out_size: int) -> tuple[Linear, nn.Linear]:
    ours = Linear(in_size, out_size)
    reference = nn.Linear(in_size, out_size)
    reference.load_state_dict(ours.state_dict())
    return ours, reference


@pytest.mark.parametrize("shape", [(7, 8), (3, 5, 8), (2, 3, 4, 8), (0, 8)])
@pytest.mark.parametrize("input_grad", [False, True])
def test_values_and_gradients_are_those_of_nn_linear(shape, input_grad):
    torch.manual_seed(0)
    ours, reference = twins(8, 6)
    x = torch.randn(shape, dtype=torch.float64)
    ours.double(), reference.double()
    x_ours, x_ref = x.clone().requires_grad_(input_grad), x.clone().requires_grad_(input_grad)
    grad = torch.randn(*shape[:-1], 6, dtype=torch.float64)
    y_ours, y_ref = ours(x_ours), reference(x_ref)
    assert y_ours.shape == y_ref.shape == (*shape[:-1], 6)
    torch.testing.assert_close(y_ours, y_ref)
    y_ours.backward(grad)
    y_ref.backward(grad)
    torch.testing.assert_close(ours.weight.grad, reference.weight.grad)
    torch.testing.assert_close(ours.bias.grad, reference.bias.grad)
    if input_grad:
        torch.testing.assert_close(x_ours.grad, x_ref.grad)
    else:
        assert x_ours.grad is None


def test_gradcheck_of_the_tall_product():
    layer = Linear(3, 4).double()
    x = torch.randn(10, 3, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(layer, (x,))


def test_without_gradients_it_is_f_linear_bit_for_bit():
    ours, reference = twins(8, 6)
    x = torch.randn(50, 8)
    with torch.no_grad():
        assert torch.equal(ours(x), reference(x))


def test_it_is_an_nn_linear_with_the_same_state_dict_keys():
    layer = Linear(8, 6)
    assert isinstance(layer, nn.Linear)
    assert set(layer.state_dict()) == {"weight", "bias"}
    nn.Linear(8, 6).load_state_dict(layer.state_dict())  # checkpoints load either way


def test_wide_layers_take_f_linear_and_narrow_ones_the_tall_product():
    narrow, wide = Linear(NARROW_INPUT, 4), Linear(NARROW_INPUT + 1, 4)
    x_narrow, x_wide = torch.randn(5, NARROW_INPUT), torch.randn(5, NARROW_INPUT + 1)
    assert narrow(x_narrow).grad_fn.name() == "_TallLinearBackward"
    assert wide(x_wide).grad_fn.name() == "AddmmBackward0"


def test_a_layer_without_bias_falls_back_to_f_linear():
    layer = Linear(4, 3, bias=False)
    x = torch.randn(5, 4)
    layer(x).sum().backward()
    assert layer.weight.grad is not None
    assert layer.weight.grad.shape == (3, 4)
