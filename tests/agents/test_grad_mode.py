import torch

from navbench.agents.common.grad_mode import without_grad


@without_grad
def _grad_inside() -> bool:
    return torch.is_grad_enabled()


def test_gradients_are_off_inside_and_as_they_were_after():
    assert torch.is_grad_enabled()
    assert _grad_inside() is False
    assert torch.is_grad_enabled()  # restored
    with torch.no_grad():
        assert _grad_inside() is False
        assert not torch.is_grad_enabled()


def test_no_graph_is_built_inside():
    w = torch.ones(3, requires_grad=True)

    @without_grad
    def double(x: torch.Tensor) -> torch.Tensor:
        return 2 * x

    assert not double(w).requires_grad
    assert double.__name__ == "double"
