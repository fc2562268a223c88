"""The floor of ``navbench bench train``: a step's matrix products, counted and timed."""

import math

import torch

from navbench.agents.common.networks import StackedMLP
from navbench.agents.common.one_column import matches_torch
from navbench.agents.common.seeding import agent_streams
from navbench.bench.floor import record_products, step_floor, time_products


def test_a_stacked_forward_and_backward_count_their_flops():
    members, batch, sizes = 3, 7, (5, 11, 3)
    net = StackedMLP(members, sizes, agent_streams(range(members), 0))
    x = torch.randn(members, batch, 5)
    forward = record_products(lambda: net(x))
    assert len(forward) == 2  # one baddbmm per layer
    assert sum(p.flops for p in forward) == 2 * members * batch * (5 * 11 + 11 * 3)
    out, tape = net.forward_taped(x)
    grads = [torch.empty_like(p) for p in net.parameters()]
    net.backward(tape, torch.ones_like(out), grads)  # once first: its probes run once a process
    backward = record_products(lambda: net.backward(tape, torch.ones_like(out), grads))
    # weight gradients of both layers, and the hidden layer's input gradient
    assert sum(p.flops for p in backward) == 2 * members * batch * (5 * 11 + 2 * 11 * 3)


def test_a_two_column_last_layer_is_left_out_where_the_loop_computes_it():
    """An actor's two actions: the compiled loop of one_column, not a matrix product."""
    members, batch = 3, 7
    net = StackedMLP(members, (5, 11, 2), agent_streams(range(members), 0))
    x = torch.randn(members, batch, 5)
    net(x)  # once first: the loop's probe (torch's products) runs once a process
    forward = record_products(lambda: net(x))
    assert len(forward) == (1 if matches_torch(2) else 2)


def test_replayed_products_keep_their_layouts_and_time_positive():
    a = torch.randn(4, 9, 6).transpose(1, 2)  # a transposed operand, as in a backward pass
    b = torch.randn(4, 9, 3)
    (product,) = record_products(lambda: torch.bmm(a, b))
    assert product.layouts[0] == ((4, 6, 9), a.stride())
    assert time_products([product], repeats=3) > 0.0
    floor = step_floor(lambda: torch.bmm(a, b), agents=4, repeats=3)
    assert math.isfinite(floor["agent_steps_per_s"]) and floor["matmul_gflops"] > 0.0
