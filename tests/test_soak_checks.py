"""make soak's rate check on made-up samples: it fails on a node that costs more per simulated
second than the rest of the graph, and on the whole graph costing more over long windows; it
does not hold the whole graph over windows too short to average out a VM's swings
(tests/ros/test_soak.py runs the whole soak on the real graph)."""

from __future__ import annotations

from drill_experiments import soak

NODES = ("plant", "controller", "spectrum", "recorder")


def samples(cost_per_sim_s, n=50, wall_step=2.0):
    """n samples wall_step wall s and 4 sim s apart: each node's CPU seconds summed at
    cost_per_sim_s(node, i) per simulated second up to sample i."""
    progress, cpu = [], dict.fromkeys(NODES, 0.0)
    for i in range(n):
        if i:
            for node in NODES:
                cpu[node] += 4.0 * cost_per_sim_s(node, i)
        progress.append((wall_step * i, 4.0 * i, dict(cpu)))
    return progress


def late(factor, nodes=NODES):
    """0.3 s per simulated second, times factor for the given nodes over the last fifth."""
    return lambda n, i: 0.3 * (factor if n in nodes and i > 40 else 1.0)


def test_a_steady_graph_passes():
    name, ok, figures = soak.rate_check(samples(late(1.0)))
    assert ok, figures
    assert name.startswith("rate held") and "plant 300 -> 300 ms (1.00x, 1.00x the least)" in figures, figures


def test_a_node_that_costs_more_per_simulated_second_fails():
    _, ok, figures = soak.rate_check(samples(late(1.5, ["controller"])))
    assert not ok and "controller 300 -> 450 ms (1.50x, 1.50x the least)" in figures, figures


def test_three_nodes_that_cost_more_fail_against_the_one_that_does_not():
    _, ok, figures = soak.rate_check(samples(late(1.3, ["plant", "spectrum", "recorder"])))
    assert not ok and "recorder 300 -> 390 ms (1.30x, 1.30x the least)" in figures, figures


def test_the_whole_graph_costing_more_over_short_windows_is_reported_not_held():
    # the CI run that failed: every node 1.18-1.30x together, windows of seconds
    _, ok, figures = soak.rate_check(samples(lambda n, i: 0.3 * (1.1 if n == "plant" and i > 40 else 1.0)
                                             * (1.18 if i > 40 else 1.0)))
    assert ok, figures
    assert "the graph 1.18x, not held: windows of 10 s of wall time, under 300" in figures, figures
    assert "plant 300 -> 389 ms (1.30x, 1.10x the least)" in figures, figures


def test_the_whole_graph_costing_more_over_long_windows_fails():
    _, ok, figures = soak.rate_check(samples(late(1.3), wall_step=60.0))
    assert not ok and "the graph 1.30x, held" in figures, figures
    _, ok, figures = soak.rate_check(samples(late(1.2), wall_step=60.0))
    assert ok and "the graph 1.20x, held" in figures, figures


def test_too_few_samples_fail_and_say_so():
    _, ok, figures = soak.rate_check(samples(late(1.0), n=5))
    assert not ok and "too few" in figures and "run longer" in figures, figures
