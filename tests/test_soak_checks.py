"""make soak's rate check on made-up samples: it fails on a node that costs more per simulated
second, and not on a machine that runs every process slower at once (tests/ros/test_soak.py
runs the whole soak on the real graph)."""

from __future__ import annotations

import sys

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import soak  # noqa: E402

NODES = ("plant", "controller")


def samples(cost_per_sim_s, probe_s, n=50):
    """n samples 2 wall s apart, 4 sim s apart: each node's CPU seconds summed at
    cost_per_sim_s(node, i) per simulated second up to sample i, and the probe probe_s(i)."""
    progress, cpu = [], dict.fromkeys(NODES, 0.0)
    for i in range(n):
        if i:
            for node in NODES:
                cpu[node] += 4.0 * cost_per_sim_s(node, i)
        progress.append((2.0 * i, 4.0 * i, dict(cpu)))
    return progress, [probe_s(i) for i in range(n)]


def test_a_steady_graph_passes():
    name, ok, figures = soak.rate_check(*samples(lambda n, i: 0.3, lambda i: 0.005))
    assert ok, figures
    assert name.startswith("rate held") and "plant 300 -> 300 ms (1.00x)" in figures, figures


def test_a_node_that_costs_more_per_simulated_second_fails():
    # the controller 1.5x dearer in the last tenth, on a machine at the same speed throughout
    grows = samples(lambda n, i: 0.3 * (1.5 if n == "controller" and i > 40 else 1.0), lambda i: 0.005)
    _, ok, figures = soak.rate_check(*grows)
    assert not ok and "controller 300 -> 450 ms (1.50x)" in figures and "probe 5.00 -> 5.00 ms, 1.00x" in figures, \
        figures


def test_a_machine_that_slows_every_process_alike_passes():
    # the CI run that failed: every node 1.3x dearer, and so the probe
    slow = lambda i: 1.3 if i > 40 else 1.0  # noqa: E731
    _, ok, figures = soak.rate_check(*samples(lambda n, i: 0.3 * slow(i), lambda i: 0.005 * slow(i)))
    assert ok, figures
    assert "plant 300 -> 390 ms (1.00x)" in figures and "probe 5.00 -> 6.50 ms, 1.30x" in figures, figures


def test_a_node_that_slows_more_than_the_machine_fails():
    slow = lambda i: 1.2 if i > 40 else 1.0  # noqa: E731
    _, ok, figures = soak.rate_check(*samples(lambda n, i: 0.3 * slow(i) * (1.3 if n == "plant" and i > 40 else 1.0),
                                              lambda i: 0.005 * slow(i)))
    assert not ok and "plant 300 -> 468 ms (1.30x)" in figures, figures


def test_too_few_samples_fail_and_say_so():
    _, ok, figures = soak.rate_check(*samples(lambda n, i: 0.3, lambda i: 0.005, n=5))
    assert not ok and "too few" in figures and "run longer" in figures, figures


def test_the_probe_measures_cpu_time():
    assert 0 < soak.machine_probe() < 1.0
