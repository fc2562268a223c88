"""The backward's narrow forms are taken only where they give ``bmm``'s numbers."""

import pytest
import torch

from navbench.agents.common.narrow_grads import input_grad_of, narrow_forms_exact, weight_grad


@pytest.mark.parametrize("inputs", [1, 5, 18, 33, 127, 128, 512])
def test_the_weight_gradient_is_bmm_s_at_every_input_width(inputs):
    """Widths whose transposed product sums otherwise (18, 33 and 127 on an AMD EPYC) keep
    ``bmm``; the others take the narrow form. Either way: ``bmm``'s numbers, and a lone member
    gets its row of the stack."""
    g = torch.Generator().manual_seed(inputs)
    for members in (1, 3, 8):
        for batch in (5, 32, 128):
            for width in (1, 2):
                x = torch.randn(members, batch, inputs, generator=g)
                d = torch.randn(members, batch, width, generator=g)
                got = torch.empty(members, inputs, width)
                weight_grad(x, d, got)
                assert torch.equal(got, torch.bmm(x.transpose(1, 2), d))
                lone = torch.empty(1, inputs, width)
                weight_grad(x[-1:], d[-1:], lone)
                assert torch.equal(lone, got[-1:])
                w_t = torch.randn(members, width, inputs, generator=g)
                assert torch.equal(input_grad_of(d, w_t), torch.bmm(d, w_t))


@pytest.mark.parametrize("inputs", [18, 33, 127])
def test_the_probe_refuses_a_width_whose_transposed_form_sums_otherwise(inputs):
    """On an AMD EPYC (Zen 2) these widths' transposed weight gradients differ from ``bmm``'s
    in the last bits; wherever a sample shows it, the probe must have said no."""
    g = torch.Generator().manual_seed(inputs + 1)
    x, d = torch.randn(2, 64, inputs, generator=g), torch.randn(2, 64, 1, generator=g)
    transposed = torch.bmm(d.transpose(1, 2), x).transpose(1, 2)
    if not torch.equal(transposed, torch.bmm(x.transpose(1, 2), d)):
        assert not narrow_forms_exact(inputs)
