#!/usr/bin/env python3
"""`make soak`: the closed-loop graph at 1 kHz of sim time for hours of simulated time, then
checks that nothing grew, slowed, tripped or was lost.

Run only on loopback: `scripts/loopback.sh .venv/bin/python -m drill_experiments.soak
[--sim-hours H] [--rtf R] [--out DIR]`. The graph is the field set's: drill_plant with node.publish_rate 1000
(one /joint_states per sim.dt step), node.publish_clock and node.lockstep (so the loop's
physics does not depend on how busy the machine is, and the run goes as fast as the loop
answers, at most --rtf times real time); drill_controller (gain_scheduled, 6 rad/s);
drill_spectrum (defaults); `drill_bag record` of /joint_states, /drill/safety and
/drill/spectrum/bit_speed. This script steps the setpoint between 6 and 8 rad/s and the WOB
between 0 and the Fig. 3.13 load every --step-every simulated seconds, and samples every
node's VmRSS and CPU every few wall seconds. Sim time is followed on the spectra's stamps: at
1 kHz, /joint_states is too fast for rclpy on a small machine, and the recorder has it all.

At the end (exit 1 if any check fails, each printed with its figures):
- every node ran to the end;
- /drill/safety never left normal service;
- memory: each node's VmRSS at the end within max(4 MiB, 5 %) of its value half-way through
  the run. A leak grows through the second half as it did through the first; the start-up
  growth levels off: the recorder went from 17 to 22 MiB over its first minute of wall time
  (heaptrack: its live heap rose from 10.3 to 11.9 MiB in the first 35 s and then stayed
  there; the rest was the allocator's per-thread arenas), so a reference at 10 % of a short
  run fell inside it;
- rate: each node's CPU time per simulated second over the last 10 % of the run against its
  figure over the 10 % after warm-up (a node that slows down, e.g. through a growing queue or
  a leak it walks, costs more per sample). On a busy 2-core VM that ratio moves for every node
  at once: in five 0.04 h runs here and on CI, all four nodes' ratios sat within 11 % of each
  other while they went, together, anywhere from 0.66x to 1.30x, the wall rate moving the other way
  (CPU time leaves out waiting for a core, but not a slower core, and this VM's speed swings
  by 20-40 % over minutes). A timed piece of Python work did not follow those swings (0.92x
  in the run where the nodes went 1.13-1.19x). So the check has two parts:
  - each node's ratio at most 1.25 times the smallest of the four: one node, or three, that
    slow down while another does not;
  - the smallest ratio at most 1.25: the whole graph slowing down. This part counts only
    when each window spans at least 5 minutes of wall time; over shorter ones it is reported
    and not held (a 2 h run takes 40-55 min of wall time here: windows of 4-5.5 min).
  The wall rate is reported beside it;
- every spectrum's measured sample rate within 0.5 % of 1 kHz (a gap in what the spectrum
  node received would lower it);
- the bag: every /joint_states stamp from the first recorded to the last is there, once, and
  on the plant's 1 ms step grid to the nanosecond (a clock summed step by step drifts off it).
The table goes to stdout and OUT/soak.md (and, with the default --out, to docs/results/soak.md,
which the docs link to); every sample the checks read (wall and sim time,
each node's CPU seconds and VmRSS) to OUT/soak_samples.csv."""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import results
from .bench.graph_bench import BIN, ROOT, Ros, cpu_seconds, memory_kib
from .live import launch

FIELD = "params/field.yaml"
DEFAULT_OUT = ROOT / "bags" / "soak"
RATE = 1000.0  # [Hz] node.publish_rate
PERIOD_NS = round(1e9 / RATE)
SETPOINTS = (6.0, 8.0)  # [rad/s]
WOBS = (0.0, 97347.0)  # [N]: no load, and the Fig. 3.13 load (model.md, Table 3.2 case 1)
RSS_SLACK_KIB, RSS_SLACK_SHARE = 4096, 0.05
MAX_COST_RATIO = 1.25
SAMPLE_RATE_TOL = 0.005
SAMPLE_EVERY = 2.0  # [s] of wall time between samples of every node's VmRSS and CPU
MIN_SAMPLES = 10  # the rate check compares two windows of a tenth of the run each
GRAPH_MIN_WINDOW = 300.0  # [s] of wall time per window before the whole graph's slowdown is held


def log(msg: str) -> None:
    print(f"soak: {msg}", file=sys.stderr, flush=True)


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim-hours", type=float, default=2.0, help="simulated time to run [h] (default 2)")
    ap.add_argument("--rtf", type=float, default=20.0,
                    help="node.real_time_factor: the fastest the plant may run; lockstep may hold it back")
    ap.add_argument("--step-every", type=float, default=600.0,
                    help="simulated seconds between setpoint/WOB steps (default 600)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help="output directory (default: the table also to docs/results/soak.md)")
    a = ap.parse_args(argv)
    if not a.sim_hours > 0 or not a.rtf > 0 or not a.step_every > 0:
        ap.error("--sim-hours, --rtf and --step-every must be positive")
    return a


def stamp_s(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def bag_joint_stamps(bag: Path):
    """Header stamps (ns) of every /joint_states in the bag, in file order (the bag's
    publish_time is the header stamp)."""
    import yaml
    from mcap.reader import make_reader
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    parts = []
    for f in meta["relative_file_paths"]:
        with (bag / f).open("rb") as fh:
            parts.append(np.fromiter((m.publish_time for _, _, m in
                                      make_reader(fh).iter_messages(topics=["/joint_states"])), dtype=np.int64))
    return np.concatenate(parts)


def window(samples, lo: float, hi: float) -> tuple[float, float, dict[str, float]]:
    """(wall s, sim s, CPU s per node) between the samples nearest the fractions lo and hi of
    the run."""
    n = len(samples) - 1
    i = min(round(lo * n), n - 1)
    a, b = samples[i], samples[max(round(hi * n), i + 1)]
    return b[0] - a[0], b[1] - a[1], {k: b[2][k] - a[2][k] for k in b[2]}


def write_samples(path: Path, progress, rss: dict[str, list[int]]) -> None:
    """Every few wall seconds' sample, one row each: what the memory and rate checks read, so a
    failing check can be looked at as a curve (a leak climbs; a start-up transient levels off)."""
    nodes = list(rss)
    rows = ["wall_s,sim_s," + ",".join(f"{n}_cpu_s,{n}_rss_kib" for n in nodes)]
    t0 = progress[0][0]
    for i, (wall, sim, cpu) in enumerate(progress):
        rows.append(f"{wall - t0:.2f},{sim:.3f}," + ",".join(f"{cpu[n]:.2f},{rss[n][i]}" for n in nodes))
    path.write_text("\n".join(rows) + "\n")


def rate_check(progress) -> tuple[str, bool, str]:
    """The rate check (module doc) on the samples: (name, passed, figures)."""
    name = "rate held: CPU per simulated second"
    w1, s1, c1 = window(progress, 0.1, 0.2)
    w2, s2, c2 = window(progress, 0.9, 1.0)
    if len(progress) < MIN_SAMPLES or s1 <= 0 or s2 <= 0:
        return (name, False,
                f"{len(progress)} samples over {progress[-1][1] - progress[0][1]:.0f} simulated s: too few "
                f"to compare two windows (at least {MIN_SAMPLES}, one every {SAMPLE_EVERY:g} s of wall "
                "time); run longer")
    cost = {n: (c1[n] / s1, c2[n] / s2) for n in c1}  # CPU s per simulated s
    ratio = {n: b / a for n, (a, b) in cost.items()}
    graph = min(ratio.values())  # what every node saw: the machine's share, or the graph's
    held = min(w1, w2) >= GRAPH_MIN_WINDOW
    ok = all(r <= MAX_COST_RATIO * graph for r in ratio.values()) and (not held or graph <= MAX_COST_RATIO)
    return (name, ok,
            ", ".join(f"{n} {1e3 * a:.0f} -> {1e3 * b:.0f} ms ({ratio[n]:.2f}x, {ratio[n] / graph:.2f}x the least)"
                      for n, (a, b) in cost.items())
            + f" (10-20 % of the run -> last 10 %); the graph {graph:.2f}x, "
            + ("held" if held else f"not held: windows of {min(w1, w2):.0f} s of wall time, under "
               f"{GRAPH_MIN_WINDOW:.0f}")
            + f"; wall rate {s1 / w1:.1f}x -> {s2 / w2:.1f}x real time, {RATE * s1 / w1:.0f} -> "
            f"{RATE * s2 / w2:.0f} /joint_states per wall second")


def main(argv=None) -> int:
    a = parse_args(argv)
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        log("refusing to run off loopback: use scripts/loopback.sh (or make soak)")
        return 2
    from drill_msgs.msg import SafetyState, Spectrum
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    sim_end = a.sim_hours * 3600.0
    out = a.out
    bag = out / "soak_bag"
    shutil.rmtree(bag, ignore_errors=True)
    (out / "logs").mkdir(parents=True, exist_ok=True)
    g = launch.Graph(out / "logs", "soak", bin_dir=BIN, stop_timeout=15.0, log=log)
    ros = None
    safety: list = []
    spectra: list[tuple[float, float]] = []  # (stamp, measured sample rate): a spectrum is 33 kB
    try:
        g.start_node("plant", FIELD, {"node.publish_rate": RATE, "node.real_time_factor": a.rtf,
                                      "node.lockstep": True, "node.publish_clock": True})
        g.start_node("controller", FIELD, {"node.initial_setpoint": SETPOINTS[0]})
        g.start_node("spectrum")
        g.start_node("recorder", record_dir=bag,
                     topics=["/joint_states", "/drill/safety", "/drill/spectrum/bit_speed"])
        # rclpy joins once every Rust endpoint exists. Joining while a node was still creating
        # its endpoints lost some of them in rclpy's view, for good, in 5 of 70 start-ups here
        # (docs/graph.md, "Known issue": Fast DDS acknowledged the endpoints'
        # discovery samples and never reported the endpoints).
        g.wait_ready(60)
        ros = Ros()
        node = ros.node
        node.create_subscription(SafetyState, "/drill/safety", safety.append,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        node.create_subscription(Spectrum, "/drill/spectrum/bit_speed",
                                 lambda m: spectra.append((stamp_s(m), m.sample_rate)), 100)
        setpoint = node.create_publisher(Float64, "/drill/speed_setpoint", 10)
        wob = node.create_publisher(Float64, "/drill/wob_command", 10)
        ros.spin_until({"recorder subscribed": lambda: node.count_subscribers("/joint_states") >= 3,
                        "setpoint matched": lambda: setpoint.get_subscription_count() > 0,
                        "first spectrum": lambda: len(spectra) > 0}, 60, g, "start-up")
        pids = {n: p.pid for n, p in g.procs.items()}
        t_wall0 = time.monotonic()
        cpu0 = {n: cpu_seconds(pid) for n, pid in pids.items()}
        progress: list[tuple[float, float, dict[str, float]]] = []  # (wall, sim, CPU s per node)
        rss: dict[str, list[int]] = {n: [] for n in pids}
        next_step, k = a.step_every, 0
        next_report = time.monotonic()
        while True:
            ros.spin_for(SAMPLE_EVERY)
            g.check_alive()
            t_sim = spectra[-1][0]
            progress.append((time.monotonic(), t_sim, {n: cpu_seconds(pid) for n, pid in pids.items()}))
            for n, pid in pids.items():
                rss[n].append(memory_kib(pid)["VmRSS"])
            while t_sim >= next_step:
                k += 1
                setpoint.publish(Float64(data=SETPOINTS[k % 2]))
                wob.publish(Float64(data=WOBS[(k // 2) % 2]))
                next_step += a.step_every
            if time.monotonic() >= next_report:
                rate = t_sim / max(time.monotonic() - t_wall0, 1e-9)
                log(f"sim {t_sim / 3600:.3f} of {a.sim_hours} h, {rate:.1f}x real time, "
                    + ", ".join(f"{n} {v[-1] / 1024:.1f} MiB" for n, v in rss.items()))
                next_report += 60.0
            if t_sim >= sim_end:
                break
        wall = time.monotonic() - t_wall0
        cpu = {n: (cpu_seconds(pid) - cpu0[n]) / wall for n, pid in pids.items()}
        hwm = {n: memory_kib(pid)["VmHWM"] for n, pid in pids.items()}
        g.check_alive()
    finally:
        g.close()
        if ros is not None:
            ros.close()

    rc = {n: p.returncode for n, p in g.procs.items()}
    stamps = bag_joint_stamps(bag)
    first, last = int(stamps.min()), int(stamps.max())
    expected = (last - first) // PERIOD_NS + 1
    distinct = np.unique(stamps).size
    # The plant's clock is the step count times sim.dt: every stamp a whole number of periods.
    rem = stamps % PERIOD_NS
    off = np.minimum(rem, PERIOD_NS - rem)
    off_grid, worst_off = int(np.count_nonzero(off)), int(off.max())

    checks: list[tuple[str, bool, str]] = []
    checks.append(("every node ran to the end and exited 0 on SIGINT", all(v == 0 for v in rc.values()),
                   ", ".join(f"{n} {v}" for n, v in rc.items())))
    bad = [s for s in safety if s.state != SafetyState.STATE_NORMAL]
    checks.append(("/drill/safety stayed normal", bool(safety) and not bad,
                   f"{len(safety)} states received, {len(bad)} not normal"
                   + (f" (first: {bad[0].state_name}: {bad[0].reason})" if bad else "")))
    for n, v in rss.items():
        ref, end = v[len(v) // 2], v[-1]
        slack = max(RSS_SLACK_KIB, RSS_SLACK_SHARE * ref)
        checks.append((f"{n} memory flat", end <= ref + slack,
                       f"VmRSS {ref / 1024:.1f} MiB half-way, {end / 1024:.1f} MiB at the end, "
                       f"peak {hwm[n] / 1024:.1f} MiB; CPU {100 * cpu[n]:.0f} % of a core"))
    checks.append(rate_check(progress))
    rates = [r for _, r in spectra]
    worst = max(rates, key=lambda r: abs(r - RATE))
    checks.append(("spectra saw 1 kHz", abs(worst - RATE) <= SAMPLE_RATE_TOL * RATE,
                   f"{len(spectra)} spectra, sample rate {min(rates):.2f}-{max(rates):.2f} Hz"))
    checks.append(("bag lost nothing", distinct == expected == len(stamps) and off_grid == 0,
                   f"{len(stamps)} /joint_states recorded, {distinct} distinct stamps, {expected} expected "
                   f"from {first / 1e9:.3f} s to {last / 1e9:.3f} s, {off_grid} off the 1 ms grid "
                   f"(by up to {worst_off} ns)"))

    head = (f"Soak: field set, plant at {RATE:.0f} Hz of sim time, {a.sim_hours} h simulated "
            f"({last / 1e9 / 3600:.3f} h recorded) in {wall / 60:.1f} min wall, lockstep, at most {a.rtf}x; "
            f"{platform.node()}, {os.cpu_count()} cores, load average at the end "
            f"{os.getloadavg()[0]:.2f}; {time.strftime('%Y-%m-%d %H:%M')}")
    lines = [head, "", "| check | result | figures |", "|---|---|---|"]
    lines += [f"| {name} | {'pass' if ok else 'FAIL'} | {fig} |" for name, ok, fig in checks]
    text = "\n".join(lines) + "\n"
    (out / "soak.md").write_text(text)
    results.publish("soak.md", "soak", __spec__.name, text, out, DEFAULT_OUT)
    write_samples(out / "soak_samples.csv", progress, rss)
    print(text)
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
