#!/usr/bin/env python3
"""`make bench`, the live part: the ROS 2 graph at 1 kHz, as one Markdown table (OUT/graph.md, and
docs/results/graph.md after a whole run to the default --out).

Run only on loopback: `scripts/loopback.sh .venv/bin/python -m drill_experiments.bench.graph_bench
[--duration S] [--out bags/bench]`. Three graphs are started in turn by the graph launcher
(drill_experiments.live.launch), each node ended by its PID (SIGINT, then wait):

A. The 1 kHz graph for --duration seconds: drill_plant on params/field.yaml with
   node.publish_rate 1000 and real_time_factor 1 (one /joint_states per sim.dt step),
   drill_controller (its default gain_scheduled loop, initial setpoint 6 rad/s), drill_spectrum
   (default window and period) and `drill_bag record` (every drill stream). Measured there:
   - /joint_states period jitter at two receivers: this rclpy subscriber (receive time taken
     first thing in the callback, time.monotonic_ns) and the Rust recorder (the bag's log time,
     taken when its polling loop takes the sample). Both: receive-interval deviation from the
     1 ms period, and receive time against the header stamp (lateness over the earliest).
   - messages lost: stamps counted at both receivers over the same stamp range, expected =
     (last - first) / period + 1.
   - CPU per node (user+sys from /proc/PID/stat over the window's wall time), the machine's
     busy share (/proc/stat: how much of it was other work) and memory (VmRSS at the window's
     start, middle and end, VmHWM at its end; --duration 600 is the 10-minute memory run).
   - the raw samples of both receivers go to OUT/graph_1khz_samples.npz.
   Where a figure misses, the table says who limited it: the rclpy receipt minus the recorder's
   of the same samples; each main thread's running / waiting-for-a-CPU share (schedstat); the
   machine's busy share and CPU pressure (/proc/stat, PSI); UDP receive-buffer drops in the
   namespace (/proc/net/snmp).
   - the recorder: messages/s and MB/s written (metadata.yaml and the files' size).
B. Latency, in a graph of plant (1 kHz), drill_controller in open_loop (its armature voltage is
   a fixed function of the setpoint, so it changes on the first control step after a new one)
   and drill_spectrum: rclpy publishes /drill/speed_setpoint alternating two values; controller
   latency = publish -> receipt of the first /drill/drive_command with a changed value;
   end-to-end = publish -> receipt of the first /joint_states whose effort[0] (motor torque)
   jumps by more than 4x the largest step-to-step change of the 100 messages before it; and the
   same sample by its stamp mapped to the receive clock (stamp + the run's smallest receipt -
   stamp), which leaves out the rclpy receiver's own queueing.
C. Recorder ceiling: the plant at real_time_factor 10, 20 and 40 (--ceiling-rtf), publish_rate
   1000 (10 k /joint_states per second at 10x, and as many again on each of its other three
   topics), recorded by `drill_bag record` (every drill stream) alone: received / expected
   stamps in the bag, and the rate the plant achieved (it may be the one that cannot keep up).
   The plant's and recorder's main threads are sampled every ~1 ms (running, or the system call
   they sleep in: clock_nanosleep = pacing or idle polling, futex = blocked, e.g. in a reliable
   writer's full send window), overall and during the recorder's longest pause.

Every figure is measured in this run; nothing is hard-coded but the test conditions.
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import re
import shlex
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .. import results
from ..live import launch
from ..repo import ROOT

BIN = ROOT / "target" / "release"
FIELD = "params/field.yaml"
CLK_TCK = os.sysconf("SC_CLK_TCK")

RATE = 1000.0  # [Hz] node.publish_rate of the 1 kHz graph
PERIOD_NS = round(1e9 / RATE)
SETPOINT = 6.0  # [rad/s] graph A's controller setpoint
LATENCY_SETPOINTS = (5.0, 6.0)  # [rad/s] graph B alternates these
TIMEOUT_S = 3.0  # [s] a setpoint step without both responses by then counts as unanswered
LATE_MS = 3.0  # [ms] a sample this much later than the earliest is counted as late at a receiver
CEILING_RTFS = "10,20,40"  # real-time factors of the recorder's ceiling runs (1 kHz of sim time each)


def log(msg: str) -> None:
    print(f"graph_bench: {msg}", file=sys.stderr, flush=True)


# --- processes ------------------------------------------------------------------------------

class Graph(launch.Graph):
    """One graph of this benchmark, started, supervised and stopped by the launcher (its
    events logged as the benchmark's): `start(name, exe, *argv)`, `wait_ready()` before the
    rclpy node joins, `check_alive()`, `stop(name)`, `close()`; logs LOGDIR/LABEL-NAME.log."""

    def __init__(self, logdir: Path, label: str):
        super().__init__(logdir, label, bin_dir=BIN, stop_timeout=15.0, log=log)


def cpu_seconds(pid: int) -> float:
    """user + sys CPU seconds of a process (all its threads) from /proc/PID/stat."""
    rest = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(rest[11]) + int(rest[12])) / CLK_TCK  # fields 14 and 15 (utime, stime)


def memory_kib(pid: int) -> dict[str, int]:
    out = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        k, _, v = line.partition(":")
        if k in ("VmRSS", "VmHWM"):
            out[k] = int(v.split()[0])
    return out


def main_thread_sched(pid: int) -> tuple[int, int]:
    """(ns on a CPU, ns runnable but waiting for one) of a process's main thread (schedstat)."""
    on, wait, _ = Path(f"/proc/{pid}/task/{pid}/schedstat").read_text().split()
    return int(on), int(wait)


def udp_counters() -> dict[str, int]:
    """This network namespace's UDP counters (/proc/net/snmp): in loopback.sh's own namespace
    they count only this benchmark's DDS traffic."""
    head, vals = [ln.split()[1:] for ln in Path("/proc/net/snmp").read_text().splitlines() if ln.startswith("Udp:")]
    return dict(zip(head, map(int, vals)))


def own_netns() -> bool:
    return [ln.split(":")[0].strip() for ln in Path("/proc/net/dev").read_text().splitlines()[2:]] == ["lo"]


# x86_64 syscall numbers of the places a main thread waits.
SYSCALLS = {"230": "clock_nanosleep", "35": "nanosleep", "202": "futex", "7": "poll", "232": "epoll_wait",
            "281": "epoll_pwait", "0": "read", "1": "write", "44": "sendto", "45": "recvfrom", "46": "sendmsg"}


def thread_state(pid: int) -> str:
    """What a process's main thread is doing now: "runnable" (on or waiting for a CPU), or the
    system call it sleeps in."""
    try:
        state = Path(f"/proc/{pid}/task/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        if state == "R":
            return "runnable"
        nr = Path(f"/proc/{pid}/task/{pid}/syscall").read_text().split()[0]
        if nr == "running":  # it got a CPU between the two reads
            return "runnable"
    except (OSError, IndexError):
        return "unknown"
    return SYSCALLS.get(nr, f"syscall {nr}") if platform.machine() == "x86_64" else f"syscall {nr}"


class StateSampler:
    """Counts the main-thread states of some processes, sampled about every millisecond."""

    def __init__(self, pids: dict[str, int]):
        self.pids = pids
        self.times: list[int] = []  # realtime ns, the clock of the bags' log times
        self.states: dict[str, list[str]] = {n: [] for n in pids}

    def run(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.times.append(time.time_ns())
            for n, pid in self.pids.items():
                self.states[n].append(thread_state(pid))
            time.sleep(0.001)

    def text(self, n: str, t0: int | None = None, t1: int | None = None) -> str:
        """Shares of the sampled states, over the run or between realtime t0 and t1 [ns]."""
        c: dict[str, int] = {}
        for t, st in zip(self.times, self.states[n]):
            if t0 is None or t0 <= t <= t1:
                c[st] = c.get(st, 0) + 1
        total = sum(c.values())
        if not total:
            return "main thread not sampled then"
        top = sorted(c.items(), key=lambda kv: -kv[1])[:4]
        return f"main thread ({total} samples): " + ", ".join(f"{100 * v / total:.0f} % {k}" for k, v in top)


def psi_total_us(kind: str) -> int | None:
    """Total µs some task stalled on `kind` (cpu, io, memory), from /proc/pressure (PSI)."""
    try:
        line = Path(f"/proc/pressure/{kind}").read_text().splitlines()[0]
    except OSError:
        return None
    return int(line.rsplit("total=", 1)[1])


def cpu_jiffies() -> list[int]:
    """The machine's `cpu` line of /proc/stat: user nice system idle iowait irq softirq steal."""
    return [int(x) for x in Path("/proc/stat").read_text().splitlines()[0].split()[1:9]]


@dataclass
class Usage:
    """CPU over a window and memory at its start and end, per process."""
    pids: dict[str, int]
    t0: float = 0.0
    cpu0: dict[str, float] = field(default_factory=dict)
    rss0: dict[str, int] = field(default_factory=dict)
    wall: float = 0.0
    cpu: dict[str, float] = field(default_factory=dict)
    rss1: dict[str, int] = field(default_factory=dict)
    hwm: dict[str, int] = field(default_factory=dict)
    rss: dict[str, list[int]] = field(default_factory=dict)  # VmRSS every sample() [KiB]
    jiffies0: list[int] = field(default_factory=list)
    sched0: dict[str, tuple[int, int]] = field(default_factory=dict)
    # main thread over the window: shares of wall time on a CPU and waiting for one (runqueue)
    on_cpu: dict[str, float] = field(default_factory=dict)
    runq: dict[str, float] = field(default_factory=dict)
    machine: dict[str, float] = field(default_factory=dict)  # shares of all cores over the window
    udp0: dict[str, int] = field(default_factory=dict)
    psi0: int | None = None
    cpu_pressure: float | None = None  # share of the window some task waited for a CPU (PSI)
    udp: dict[str, int] = field(default_factory=dict)  # UDP counters' increase over the window

    def sample(self) -> None:
        for n, pid in self.pids.items():
            self.rss.setdefault(n, []).append(memory_kib(pid)["VmRSS"])

    def begin(self) -> None:
        self.udp0 = udp_counters()
        self.psi0 = psi_total_us("cpu")
        self.jiffies0 = cpu_jiffies()
        self.t0 = time.monotonic()
        for n, pid in self.pids.items():
            self.cpu0[n] = cpu_seconds(pid)
            self.sched0[n] = main_thread_sched(pid)
            self.rss0[n] = memory_kib(pid)["VmRSS"]
        self.sample()

    def end(self) -> None:
        self.wall = time.monotonic() - self.t0
        d = [b - a for a, b in zip(self.jiffies0, cpu_jiffies())]
        total = sum(d) or 1
        self.machine = {"busy": (total - d[3] - d[4]) / total, "steal": d[7] / total}
        self.udp = {k: v - self.udp0.get(k, 0) for k, v in udp_counters().items()}
        psi = psi_total_us("cpu")
        if psi is not None and self.psi0 is not None:
            self.cpu_pressure = (psi - self.psi0) / 1e6 / self.wall
        for n, pid in self.pids.items():
            self.cpu[n] = (cpu_seconds(pid) - self.cpu0[n]) / self.wall
            on, wait = main_thread_sched(pid)
            self.on_cpu[n] = (on - self.sched0[n][0]) / 1e9 / self.wall
            self.runq[n] = (wait - self.sched0[n][1]) / 1e9 / self.wall
            m = memory_kib(pid)
            self.rss1[n], self.hwm[n] = m["VmRSS"], m["VmHWM"]
        self.sample()

    def thread_text(self, n: str) -> str:
        """The main thread's wall time: running, runnable waiting for a CPU, and the rest (asleep
        or blocked)."""
        rest = 1 - self.on_cpu[n] - self.runq[n]
        return (f"main thread {100 * self.on_cpu[n]:.0f} % running, {100 * self.runq[n]:.0f} % waiting "
                f"for a CPU, {100 * rest:.0f} % asleep/blocked")

    def machine_text(self) -> str:
        ncpu = os.cpu_count() or 1
        ours = sum(self.cpu.values()) / ncpu
        m = self.machine
        rest = m["busy"] - ours
        rest_text = f"{100 * rest:.0f} %" if rest > 0.03 else "~0 %"
        psi = "" if self.cpu_pressure is None else (
            f"; some task waited for a CPU {100 * self.cpu_pressure:.0f} % of the time (PSI)")
        return (f"{100 * m['busy']:.0f} % of all {ncpu} cores busy: these processes {100 * ours:.0f} %, "
                f"the rest (other work on the machine, kernel) {rest_text}; steal {100 * m['steal']:.1f} %{psi}")

    def udp_text(self) -> str:
        u = self.udp
        where = "this network namespace" if own_netns() else "the whole machine (no namespace of its own)"
        return (f"UDP in {where}: {u.get('InDatagrams', 0)} datagrams received, {u.get('RcvbufErrors', 0)} dropped "
                f"for a full receive buffer, {u.get('InErrors', 0)} errors")


# --- rclpy ----------------------------------------------------------------------------------

class Ros:
    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node("graph_bench")
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)

    def spin_for(self, seconds: float, every: float = 0.0, tick=None) -> None:
        """Spins for `seconds`; calls `tick()` every `every` seconds if given."""
        now = time.monotonic()
        end, next_tick = now + seconds, now + every
        while (now := time.monotonic()) < end:
            if tick is not None and now >= next_tick:
                tick()
                next_tick += every
            self.ex.spin_once(timeout_sec=min(0.05, max(0.0, end - now)))

    def spin_until(self, conds: dict, timeout: float, graph: Graph, what: str) -> None:
        """Spins until every condition (label -> callable) holds; names the ones that do not."""
        end = time.monotonic() + timeout
        while not all(c() for c in conds.values()):
            if time.monotonic() > end:
                failed = [k for k, c in conds.items() if not c()]
                raise RuntimeError(f"{what}: not within {timeout} s: {', '.join(failed)}\n{self.graph_text()}")
            graph.check_alive()
            self.ex.spin_once(timeout_sec=0.05)

    def graph_text(self) -> str:
        """What this rclpy node has discovered, for a start-up that timed out: which endpoint is
        missing, seen from the side that waited for it; and the namespace's UDP drops."""
        n = self.node
        lines = [f"the graph as rclpy sees it: nodes {sorted(n.get_node_names())}"]
        for topic, _ in sorted(n.get_topic_names_and_types()):
            pubs = sorted(i.node_name for i in n.get_publishers_info_by_topic(topic))
            subs = sorted(i.node_name for i in n.get_subscriptions_info_by_topic(topic))
            lines.append(f"  {topic}: published by {pubs}, subscribed by {subs}")
        u = udp_counters()
        lines.append(f"UDP: {u.get('InDatagrams', 0)} datagrams received, {u.get('RcvbufErrors', 0)} dropped for a "
                     f"full receive buffer, {u.get('InErrors', 0)} errors")
        return "\n".join(lines)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.shutdown()


READER_DEPTH = 1000  # keep-last depth of this script's readers and of drill_bag's


def stream_qos(depth: int = READER_DEPTH):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    # The nodes' stream profile (reliable, volatile, keep-last 1000): a reader that falls
    # behind for a moment keeps every sample instead of overwriting its 10 newest.
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


class JointStateLog:
    """Every /joint_states sample: receive time (monotonic ns), header stamp (ns), effort[0]."""

    def __init__(self, ros: Ros, keep_effort: bool = False):
        from sensor_msgs.msg import JointState
        self.recv: list[int] = []
        self.stamp: list[int] = []
        self.effort: list[float] = []
        recv, stamp, effort, clock = self.recv, self.stamp, self.effort, time.monotonic_ns
        if keep_effort:
            def cb(m):
                recv.append(clock())
                s = m.header.stamp
                stamp.append(s.sec * 1_000_000_000 + s.nanosec)
                effort.append(m.effort[0])
        else:
            def cb(m):
                recv.append(clock())
                s = m.header.stamp
                stamp.append(s.sec * 1_000_000_000 + s.nanosec)
        self.sub = ros.node.create_subscription(JointState, "/joint_states", cb, stream_qos())


# --- statistics -----------------------------------------------------------------------------

def pct(x, q) -> float:
    return float(np.percentile(np.asarray(x, dtype=float), q)) if len(x) else float("nan")


def us(ns: float) -> str:
    """ns as a readable duration."""
    if ns != ns:
        return "n/a"
    return f"{ns / 1e6:.2f} ms" if abs(ns) >= 1e6 else f"{ns / 1e3:.0f} µs"


def spread(x) -> str:
    return f"p50 {us(pct(x, 50))}, p99 {us(pct(x, 99))}, max {us(float(np.max(x)) if len(x) else float('nan'))}"


@dataclass
class StreamStats:
    """One receiver's view of /joint_states over a stamp range [lo, hi] (ns)."""
    expected: int
    received: int  # distinct stamps
    duplicates: int
    lost: int
    gaps: int  # places where stamps jump by more than one period
    largest_gap: int  # periods missing in the largest gap
    interval_dev: np.ndarray  # |receive interval - period| [ns], consecutive stamps only
    lateness: np.ndarray  # (recv - stamp) - min(recv - stamp) [ns]
    sim_rate: float  # slope of stamp over receive time (least squares)
    k: np.ndarray  # step index of each distinct stamp (aligned with lateness)
    max_pause: int  # longest time between two receipts (in stamp order) [ns]
    max_pause_at: int  # receive time where it starts [ns]
    recv: np.ndarray  # receive time of each distinct stamp (aligned with k) [ns]


def stream_stats(recv: np.ndarray, stamp: np.ndarray, lo: int, hi: int) -> StreamStats:
    sel = (stamp >= lo) & (stamp <= hi)
    recv, stamp = recv[sel].astype(np.int64), stamp[sel].astype(np.int64)
    order = np.argsort(stamp, kind="stable")
    recv, stamp = recv[order], stamp[order]
    k = np.rint(stamp / PERIOD_NS).astype(np.int64)  # step index (stamps are sim time rounded to ns)
    k0, k1 = int(np.rint(lo / PERIOD_NS)), int(np.rint(hi / PERIOD_NS))
    expected = k1 - k0 + 1
    uniq, first = np.unique(k, return_index=True)
    dk = np.diff(uniq)
    r, s = recv[first], stamp[first]
    consecutive = np.diff(uniq) == 1
    interval_dev = np.abs(np.diff(r)[consecutive] - PERIOD_NS)
    off = r - s
    lateness = off - off.min() if len(off) else off
    rate = float(np.polyfit((r - r[0]) / 1e9, (s - s[0]) / 1e9, 1)[0]) if len(r) > 2 else float("nan")
    return StreamStats(
        expected=expected, received=len(uniq), duplicates=len(k) - len(uniq),
        lost=expected - len(uniq), gaps=int(np.sum(dk > 1)),
        largest_gap=int(dk.max() - 1) if len(dk) else 0,
        interval_dev=interval_dev, lateness=lateness,
        sim_rate=rate, k=uniq, max_pause=int(np.diff(r).max()) if len(r) > 1 else 0,
        max_pause_at=int(r[np.argmax(np.diff(r))]) if len(r) > 1 else 0, recv=r)


def loss_text(st: StreamStats, rate: float | None = None, behind: np.ndarray | None = None,
              behind_what: str = "", at_gaps: np.ndarray | None = None) -> str:
    """Loss at a receiver and, if any, what its receive times say: a reader keeps READER_DEPTH
    samples, so falling further behind than that (rate: samples per wall second) loses some."""
    t = (f"{st.lost} lost of {st.expected} ({100 * st.lost / st.expected:.3f} %)"
         f"; {st.received} received")
    if st.lost:
        t += f" in {st.gaps} gaps, largest {st.largest_gap}"
        if behind is not None:
            t += (f"; it was up to {us(float(behind.max()))} behind {behind_what}"
                  + (f" (median {us(float(np.median(at_gaps)))} just before its gaps)" if at_gaps is not None else "")
                  + f", its queue holds {READER_DEPTH} samples = {us(READER_DEPTH * PERIOD_NS)}")
        elif rate is None:  # rtf 1: stamps and receive times on the same time scale
            t += (f"; it fell up to {us(float(st.lateness.max()))} behind, its queue holds "
                  f"{READER_DEPTH} samples = {us(READER_DEPTH * PERIOD_NS)}")
        else:
            t += (f"; its longest pause between receipts {us(st.max_pause)} = {st.max_pause * rate / 1e9:.0f} "
                  f"samples at the achieved rate, its queue holds {READER_DEPTH}")
    if st.duplicates:
        t += f"; {st.duplicates} duplicates"
    return t


# --- bags -----------------------------------------------------------------------------------

@dataclass
class Bag:
    messages: int
    duration_s: float
    bytes: int
    topics: dict[str, int]
    js_log: np.ndarray  # /joint_states log times (receive, realtime ns)
    js_stamp: np.ndarray  # /joint_states publish times (header stamps, ns)


def read_bag(path: Path) -> Bag:
    from mcap.reader import make_reader
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    log_t, stamp_t = [], []
    size = 0
    for f in meta["relative_file_paths"]:
        size += (path / f).stat().st_size
        with (path / f).open("rb") as fh:
            for _, _, m in make_reader(fh).iter_messages(topics=["/joint_states"]):
                log_t.append(m.log_time)
                stamp_t.append(m.publish_time)
    return Bag(messages=int(meta["message_count"]), duration_s=meta["duration"]["nanoseconds"] / 1e9,
               bytes=size,
               topics={t["topic_metadata"]["name"]: int(t["message_count"]) for t in meta["topics_with_message_count"]},
               js_log=np.array(log_t, dtype=np.int64), js_stamp=np.array(stamp_t, dtype=np.int64))


# --- the graphs -----------------------------------------------------------------------------

def plant_args(rate: float, rtf: float) -> list[str]:
    return ["--ros-args", "--params-file", FIELD, "-p", f"node.publish_rate:={rate}",
            "-p", f"node.real_time_factor:={rtf}"]


def late_warnings(g: Graph) -> str:
    """What the plant's log says about its pacing and about samples its writers refused."""
    text = g.log("plant")
    said = []
    if "behind its real-time schedule" in text:
        said.append("fell > 100 ms behind its schedule (it re-bases)")
    refused = sum(int(m) for m in re.findall(r"(\d+) samples could not be published", text))
    if refused:
        said.append(f"{refused} samples could not be published (a reliable send window stayed full)")
    trips = text.count("WATCHDOG")
    if trips:
        said.append(f"its watchdog tripped {trips} times (no command from the controller within watchdog.timeout)")
    return "; ".join(said) if said else "nothing on pacing, refused samples or the watchdog"


def graph_a(out: Path, logdir: Path, duration: float) -> dict:
    """The 1 kHz graph with the recorder: jitter, loss, CPU, memory, bag throughput."""
    bag_dir = out / "graph_1khz"
    shutil.rmtree(bag_dir, ignore_errors=True)
    g = Graph(logdir, "A")
    ros = None
    try:
        g.start("plant", "drill_plant", *plant_args(RATE, 1.0))
        g.start("controller", "drill_controller", "--ros-args", "--params-file", FIELD,
                "-p", f"node.initial_setpoint:={SETPOINT}")
        g.start("spectrum", "drill_spectrum", "--ros-args", "--params-file", FIELD)
        g.start("recorder", "drill_bag", "record", "-o", str(bag_dir))
        g.wait_ready()
        ros = Ros()
        js = JointStateLog(ros)
        n = ros.node
        # Discovery: the plant's writer, its four readers (controller, spectrum, recorder, us),
        # the controller's voltage reaching plant and recorder, and samples arriving here.
        ros.spin_until({
            "plant's /joint_states writer": lambda: n.count_publishers("/joint_states") >= 1,
            "4 /joint_states readers": lambda: n.count_subscribers("/joint_states") >= 4,
            "controller's voltage writer": lambda: n.count_publishers("/drill/drive_command") >= 1,
            "plant's and recorder's voltage readers": lambda: n.count_subscribers("/drill/drive_command") >= 2,
            "spectrum's writer": lambda: n.count_publishers("/drill/spectrum/bit_speed") >= 1,
            "100 samples here": lambda: len(js.recv) >= 100}, 60, g, "graph A discovery")
        usage = Usage({k: p.pid for k, p in g.procs.items()} | {"rclpy receiver (this script)": os.getpid()})
        log(f"graph A: 1 kHz graph up; measuring for {duration:g} s")
        i0 = len(js.recv)
        clock_offset = time.time_ns() - time.monotonic_ns()  # realtime (the bag's log times) - monotonic
        usage.begin()
        ros.spin_for(duration, every=duration / 10, tick=usage.sample)
        usage.end()
        i1 = len(js.recv)
        g.check_alive()
        # The recorder sees the same stamp range after the window (it is stopped afterwards).
        g.stop("recorder")
        plant_warn = late_warnings(g)
    finally:
        g.close()
        if ros is not None:
            ros.close()
    recv = np.array(js.recv[i0:i1], dtype=np.int64)
    stamp = np.array(js.stamp[i0:i1], dtype=np.int64)
    lo, hi = int(stamp.min()), int(stamp.max())
    bag = read_bag(bag_dir)
    # The raw samples, for a closer look at any figure (numpy .npz).
    np.savez_compressed(out / "graph_1khz_samples.npz", rclpy_recv_monotonic_ns=recv, rclpy_stamp_ns=stamp,
                        bag_log_realtime_ns=bag.js_log, bag_stamp_ns=bag.js_stamp)
    ra, rb = stream_stats(recv, stamp, lo, hi), stream_stats(bag.js_log, bag.js_stamp, lo, hi)
    # The same samples at both receivers: how much later rclpy had each than the Rust recorder.
    # Zero is their usual difference, the median over the samples both had no later than their
    # own median lateness (a stall of either receiver moves the difference one way or the other).
    common, ia, ib = np.intersect1d(ra.k, rb.k, return_indices=True)
    d = (ra.recv[ia] + clock_offset) - rb.recv[ib]
    la, lb = ra.lateness[ia], rb.lateness[ib]
    on_time = (la <= np.median(la)) & (lb <= np.median(lb))
    behind = d - np.median(d[on_time] if on_time.any() else d)
    gaps = np.where(np.diff(ra.k) > 1)[0]  # rclpy's last sample before each of its gaps
    at_gaps = behind[np.clip(np.searchsorted(common, ra.k[gaps]), 0, len(behind) - 1)] if len(gaps) else None
    return {"rclpy": ra, "bag_stats": rb, "rclpy_behind_recorder": behind, "behind_at_gaps": at_gaps,
            "usage": usage, "bag": bag, "bag_dir": bag_dir, "window": (hi - lo) / 1e9, "plant_warn": plant_warn}


def graph_b(logdir: Path, reps: int) -> dict:
    """Setpoint -> armature voltage -> joint_states latency, open loop at 1 kHz."""
    from std_msgs.msg import Float64
    g = Graph(logdir, "B")
    a, b = LATENCY_SETPOINTS
    ros = None
    try:
        g.start("plant", "drill_plant", *plant_args(RATE, 1.0))
        g.start("controller", "drill_controller", "--ros-args", "--params-file", FIELD,
                "-p", "controller.mode:=open_loop", "-p", f"node.initial_setpoint:={a}")
        g.start("spectrum", "drill_spectrum", "--ros-args", "--params-file", FIELD)
        g.wait_ready()
        ros = Ros()
        v_recv: list[int] = []
        v_val: list[float] = []

        def vcb(m, r=v_recv, v=v_val, clock=time.monotonic_ns):
            r.append(clock())
            v.append(m.data)
        # Created first: rclpy's executor takes ready subscriptions in creation order, so a
        # voltage waiting beside a joint_states sample is timed first.
        vsub = ros.node.create_subscription(Float64, "/drill/drive_command", vcb, stream_qos())
        js = JointStateLog(ros, keep_effort=True)
        sp = ros.node.create_publisher(Float64, "/drill/speed_setpoint", stream_qos())
        ros.spin_until({"controller's setpoint reader": lambda: sp.get_subscription_count() >= 1,
                        "200 /joint_states here": lambda: len(js.recv) >= 200,
                        "200 voltages here": lambda: len(v_recv) >= 200}, 60, g, "graph B discovery")
        # The first sample of a fresh writer can precede the reader's match (stack pitfall 6):
        # send the start setpoint's partner until the voltage changes once, then begin.
        v_start = v_val[-1]
        end = time.monotonic() + 10
        while v_val[-1] == v_start:
            if time.monotonic() > end:
                raise RuntimeError("graph B: the controller never reacted to /drill/speed_setpoint")
            sp.publish(Float64(data=b))
            ros.spin_for(0.1)
        voltage_of = {a: v_start, b: v_val[-1]}
        current = b
        usage = Usage({k: p.pid for k, p in g.procs.items()} | {"rclpy (this script)": os.getpid()})
        log(f"graph B: open loop at 1 kHz; {reps} setpoint steps {a:g} <-> {b:g} rad/s")
        usage.begin()
        ctrl, e2e, jump_stamp, pub_t, steps, wrong_value, order = [], [], [], [], [], 0, 0
        no_voltage = no_jump = 0
        unanswered: list[str] = []
        prev_jump = len(js.effort)
        rng = random.Random(7)
        for _ in range(reps):
            ros.spin_for(rng.uniform(0.15, 0.25))  # the last step's transient decays (~20 ms)
            # The baseline below must lie after that transient also when this receiver is
            # behind: 200 samples past the last jump (the transient is over in ~50).
            ros.spin_until({"200 samples past the last jump": lambda: len(js.effort) >= prev_jump + 200},
                           10, g, "graph B")
            new = a if current == b else b
            v_old = v_val[-1]
            base = np.abs(np.diff(np.array(js.effort[-101:])))
            threshold = max(4.0 * float(base.max()), 1.0)
            jv, jj = len(v_recv), len(js.recv)
            jj_pub = jj
            last_stamp = js.stamp[-1]
            t_pub = time.monotonic_ns()
            sp.publish(Float64(data=new))
            got_v = got_j = None
            deadline = time.monotonic() + TIMEOUT_S
            while (got_v is None or got_j is None) and time.monotonic() < deadline:
                ros.ex.spin_once(timeout_sec=0.01)
                while got_v is None and jv < len(v_val):
                    if v_val[jv] != v_old:
                        got_v = jv
                    jv += 1
                while got_j is None and jj < len(js.effort):
                    if abs(js.effort[jj] - js.effort[jj - 1]) > threshold:
                        got_j = jj
                    jj += 1
            current = new
            if got_v is None or got_j is None:
                no_voltage += got_v is None
                no_jump += got_j is None
                after = np.abs(np.diff(np.array(js.effort[jj_pub - 1:])))
                unanswered.append(f"voltage {'seen' if got_v is not None else 'unchanged'}, largest torque step "
                                  f"after the publish {after.max() if len(after) else float('nan'):.1f} N m vs "
                                  f"threshold {threshold:.1f} N m")
                prev_jump = len(js.effort)
                continue
            prev_jump = got_j
            if v_val[got_v] != voltage_of[new]:
                wrong_value += 1
            ctrl.append(v_recv[got_v] - t_pub)
            e2e.append(js.recv[got_j] - t_pub)
            jump_stamp.append(js.stamp[got_j])
            pub_t.append(t_pub)
            steps.append(round((js.stamp[got_j] - last_stamp) / PERIOD_NS))
            order += js.recv[got_j] < v_recv[got_v]
        usage.end()
        g.check_alive()
        plant_warn = late_warnings(g)
        # The plant's stamps on the receive clock: stamp + the smallest (receive - stamp) of the
        # run, i.e. when the sample would have arrived with the fastest delivery seen.
        floor = int(np.min(np.array(js.recv) - np.array(js.stamp)))
        e2e_stamp = np.array(jump_stamp) + floor - np.array(pub_t)
    finally:
        g.close()
        if ros is not None:
            ros.close()
    return {"ctrl": np.array(ctrl), "e2e": np.array(e2e), "e2e_stamp": e2e_stamp, "steps": np.array(steps),
            "no_voltage": no_voltage, "no_jump": no_jump, "unanswered": unanswered,
            "wrong_value": wrong_value, "before_voltage": order, "reps": reps, "usage": usage,
            "plant_warn": plant_warn, "voltages": voltage_of}


def graph_c(out: Path, logdir: Path, duration: float, rtf: float, topics: list[str]) -> dict:
    """The recorder's ceiling: plant at rtf x real time, 1 kHz of sim time, recorder alone."""
    name = "ceiling_rtf%g%s" % (rtf, "_joint_states" if topics else "")
    bag_dir = out / name
    shutil.rmtree(bag_dir, ignore_errors=True)
    g = Graph(logdir, name)
    ros = None
    try:
        g.start("plant", "drill_plant", *plant_args(RATE, rtf))
        g.start("recorder", "drill_bag", "record", "-o", str(bag_dir), *topics)
        g.wait_ready()
        ros = Ros()
        n = ros.node
        ros.spin_until({"plant's /joint_states writer": lambda: n.count_publishers("/joint_states") >= 1,
                        "recorder's /joint_states reader": lambda: n.count_subscribers("/joint_states") >= 1},
                       60, g, f"{name} discovery")
        usage = Usage({k: p.pid for k, p in g.procs.items()})
        log(f"{name}: plant at {rtf:g}x real time, recorder alone, {duration:g} s")
        sampler = StateSampler({k: p.pid for k, p in g.procs.items()})
        usage.begin()
        sampler.run(duration)  # nothing to spin here: rclpy has no subscriptions in this graph
        usage.end()
        g.check_alive()
        g.stop("recorder")
        plant_warn = late_warnings(g)
    finally:
        g.close()
        if ros is not None:
            ros.close()
    bag = read_bag(bag_dir)
    st = stream_stats(bag.js_log, bag.js_stamp, int(bag.js_stamp.min()), int(bag.js_stamp.max()))
    return {"stats": st, "bag": bag, "usage": usage, "rtf": rtf, "topics": topics or ["(default: every drill stream)"],
            "plant_warn": plant_warn, "bag_dir": bag_dir, "sampler": sampler}


LOCKSTEP_RATES = (1000.0, 100.0)  # [Hz] node.publish_rate of the lockstep runs (item: >= 10x at 1 kHz)


def graph_d(logdir: Path, duration: float, rate: float) -> dict:
    """The closed loop in lockstep: drill_controller and drill_plant alone, the plant asked for
    1000x real time, so only the controller's answers pace it. The speed comes from two
    /joint_states stamps `duration` wall seconds apart, taken by an rclpy reader that is spun only
    at those two moments (best effort, depth 1), so that it adds no load to the loop it measures;
    the first is taken 2 s after the first sample, past the plant's free run before the
    controller's first answer."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    name = f"lockstep_{rate:g}hz"
    g = Graph(logdir, name)
    ros = None
    try:
        g.start("controller", "drill_controller", "--ros-args", "--params-file", FIELD,
                "-p", f"node.initial_setpoint:={SETPOINT}")
        g.start("plant", "drill_plant", *plant_args(rate, 1000.0), "-p", "node.lockstep:=true")
        g.wait_ready()
        ros = Ros()
        got: list[tuple[float, float]] = []
        qos = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT)
        ros.node.create_subscription(
            JointState, "/joint_states",
            lambda m: got.append((time.monotonic(), m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)), qos)

        def take() -> tuple[float, float]:
            n = len(got)
            ros.spin_until({"a /joint_states sample": lambda: len(got) > n}, 60, g, f"{name} sample")
            return got[-1]

        take()
        time.sleep(2.0)  # past the free run before the controller's first answer, not a race
        w0, s0 = take()
        usage = Usage({k: p.pid for k, p in g.procs.items()})
        log(f"{name}: plant and controller in lockstep at {rate:g} Hz samples, {duration:g} s")
        usage.begin()
        time.sleep(duration)  # the measurement window: nothing is spun inside it
        usage.end()
        w1, s1 = take()
        g.check_alive()
        free = g.log("plant").count("running free until the controller answers")
    finally:
        g.close()
        if ros is not None:
            ros.close()
    speed = (s1 - s0) / (w1 - w0)
    return {"rate": rate, "speed": speed, "wall": w1 - w0, "per_sample": 1.0 / (speed * rate),
            "usage": usage, "free": free}


# --- report ---------------------------------------------------------------------------------

def build_info() -> str:
    """Which binaries ran: their build time and the repository's revision."""
    built = time.strftime("%Y-%m-%d %H:%M", time.localtime((BIN / "drill_plant").stat().st_mtime))
    try:
        rev = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rev = "unknown"
    return f"target/release built {built}, repository at {rev}"


def machine() -> str:
    cpu = "unknown CPU"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    osname = platform.system()
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                osname = line.split("=", 1)[1].strip('"')
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} logical cores ({len(os.sched_getaffinity(0))} usable); "
            f"{osname}, Linux {platform.release()}; Python {platform.python_version()}")


def rel(p) -> str:
    p = Path(p).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def mb(kib: int) -> str:
    return f"{kib / 1024:.1f} MB"


def rows_a(A: dict) -> list[list[str]]:
    ra, rb = A["rclpy"], A["bag_stats"]
    win = f"{A['window']:.0f} s window"
    late_ns = LATE_MS * 1_000_000
    late_r = set(ra.k[ra.lateness > late_ns].tolist())
    late_b = set(rb.k[rb.lateness > late_ns].tolist())
    U = A["usage"]
    rows = [
        ["/joint_states receive-interval deviation from 1 ms", spread(ra.interval_dev),
         f"rclpy subscriber (Python callback, monotonic_ns), {win}, {len(ra.interval_dev)} intervals"],
        ["/joint_states receive time vs header stamp (lateness over the earliest)", spread(ra.lateness),
         "rclpy subscriber; the plant's pacing, the transport and the receiver together"],
        ["/joint_states receive-interval deviation from 1 ms", spread(rb.interval_dev),
         "Rust: drill_bag recorder's log times (it wakes on its readers, mio)"],
        ["/joint_states receive time vs header stamp (lateness over the earliest)", spread(rb.lateness),
         "Rust: drill_bag recorder"],
        [f"samples later than {LATE_MS:g} ms (lateness as above)",
         f"rclpy {len(late_r)}, recorder {len(late_b)}, both {len(late_r & late_b)} (of {ra.expected})",
         "late at both receivers: the plant or the machine; at one only: that receiver"],
        ["plant's simulated seconds per wall second (rtf 1 asked)",
         f"{ra.sim_rate:.5f} (rclpy), {rb.sim_rate:.5f} (recorder); plant's log: {A['plant_warn']}",
         "least-squares slope of stamp over receive time"],
        ["rclpy's receipt minus the recorder's, same samples", spread(A["rclpy_behind_recorder"]),
         "0 = their usual difference when both were on time; isolates the rclpy receiver (negative: the recorder was the late one)"],
        ["/joint_states lost at 1 kHz, goal: none",
         loss_text(ra, behind=A["rclpy_behind_recorder"], behind_what="the recorder", at_gaps=A["behind_at_gaps"]),
         f"rclpy subscriber, reliable keep-last {READER_DEPTH}; stamps counted over the {win}"],
        ["/joint_states lost at 1 kHz, goal: none", loss_text(rb),
         "Rust: drill_bag recorder (bag), the same stamp range"],
    ]
    for name in U.pids:
        r = U.rss[name]
        rows.append([f"{name}: CPU, memory (1 kHz graph)",
                     f"{100 * U.cpu[name]:.1f} % of a core; RSS {mb(r[0])} -> {mb(r[len(r) // 2])} -> {mb(r[-1])}, "
                     f"peak (VmHWM) {mb(U.hwm[name])}",
                     f"user+sys / wall over {U.wall:.0f} s (/proc/PID/stat); RSS at window start -> middle -> end; "
                     + U.thread_text(name)
                     + ("; at its default window 4096, period 1 s" if name == "spectrum" else "")])
    rows.append(["machine during the 1 kHz graph", U.machine_text() + "; " + U.udp_text(),
                 "/proc/stat, /proc/net/snmp over the window"])
    bag = A["bag"]
    rows += [
        ["recorder, 1 kHz graph: written",
         f"{bag.messages / bag.duration_s:.0f} messages/s, {bag.bytes / 1e6 / bag.duration_s:.3f} MB/s "
         f"({bag.messages} messages, {bag.bytes / 1e6:.1f} MB over {bag.duration_s:.1f} s)",
         f"metadata.yaml and file size of {rel(A['bag_dir'])} ({len(bag.topics)} topics), zstd chunks"],
        ["recorder, 1 kHz graph: share of /joint_states lost in the bag",
         f"{100 * rb.lost / rb.expected:.3f} % ({rb.lost} of {rb.expected})", "stamp gaps vs expected, the window's stamp range"],
    ]
    return rows


def rows_b(L: dict) -> list[list[str]]:
    n_ok = len(L["ctrl"])
    note = (f"{n_ok} of {L['reps']} steps {LATENCY_SETPOINTS[0]:g} <-> {LATENCY_SETPOINTS[1]:g} rad/s measured; "
            f"unanswered within {TIMEOUT_S:g} s: {L['no_voltage']} voltage, {L['no_jump']} torque jump")
    if L["unanswered"]:
        note += " (" + "; ".join(L["unanswered"][:3]) + ")"
    if L["wrong_value"]:
        note += f", {L['wrong_value']} with an unexpected voltage"
    steps = L["steps"]
    U = L["usage"]
    me = "rclpy (this script)"
    return [
        ["latency: setpoint published (rclpy) -> first changed /drill/drive_command received",
         spread(L["ctrl"]), f"rclpy; controller open_loop, plant 1 kHz; {note}"],
        ["latency: setpoint published (rclpy) -> first /joint_states with the motor torque's jump received",
         spread(L["e2e"]),
         "rclpy; the jump is > 4x the largest step change of the 100 samples before; it came "
         f"{int(np.median(steps)) if n_ok else 0} (median; max {int(steps.max()) if n_ok else 0}) plant steps after "
         f"the last sample received before the publish; {L['before_voltage']} received before the voltage; "
         f"rclpy at {100 * U.cpu[me]:.0f} % of a core, {U.thread_text(me)}; plant's log: {L['plant_warn']}"],
        ["latency: setpoint published (rclpy) -> the plant's reacting /joint_states, by its stamp",
         spread(L["e2e_stamp"]),
         "the same samples, each at its stamp + the smallest (receipt - stamp) of the run: without the rclpy "
         "receiver's queueing (which the line above includes)"],
        ["machine during the latency graph", U.machine_text() + "; " + U.udp_text(),
         "/proc/stat, /proc/net/snmp over the steps"],
    ]


def rows_c(C: list[dict]) -> list[list[str]]:
    rows = []
    for c in C:
        st, cb, cu = c["stats"], c["bag"], c["usage"]
        rows.append([f"recorder ceiling: plant at {c['rtf']:g}x real time, a sample per 1 ms of sim time "
                     f"({RATE * c['rtf']:.0f} /joint_states/s asked, 4 topics)",
                     f"in the bag received/expected {st.received}/{st.expected} = {st.received / st.expected:.4f} "
                     f"({loss_text(st, RATE * st.sim_rate)}); "
                     f"{len(cb.js_stamp) / cb.duration_s:.0f} /joint_states/s, {cb.messages / cb.duration_s:.0f} messages/s, "
                     f"{cb.bytes / 1e6 / cb.duration_s:.2f} MB/s written; plant achieved {st.sim_rate:.2f}x",
                     f"drill_bag record (every drill stream), {rel(c['bag_dir'])}; plant {100 * cu.cpu['plant']:.0f} % "
                     f"of a core, {cu.thread_text('plant')}, {c['sampler'].text('plant')}; recorder "
                     f"{100 * cu.cpu['recorder']:.0f} % of a core, {cu.thread_text('recorder')}, "
                     f"{c['sampler'].text('recorder')}; during the recorder's longest pause ({us(st.max_pause)}): "
                     f"recorder {c['sampler'].text('recorder', st.max_pause_at, st.max_pause_at + st.max_pause)}, "
                     f"plant {c['sampler'].text('plant', st.max_pause_at, st.max_pause_at + st.max_pause)}; "
                     f"machine {cu.machine_text()}; {cu.udp_text()}; "
                     f"plant's log: {c['plant_warn']}"])
    return rows


def rows_d(D: list[dict]) -> list[list[str]]:
    rows = []
    for d in D:
        u = d["usage"]
        goal = " (goal >= 10)" if d["rate"] == 1000.0 else ""
        rows.append([f"lockstep closed loop at {d['rate']:g} Hz samples: simulated s per wall s",
                     f"{d['speed']:.1f}{goal}; {us(d['per_sample'] * 1e9)} of wall per sample (the plant's steps, "
                     f"its publish, the controller's step and its answer); the plant ran free "
                     f"{d['free']} times (no answer within its patience)",
                     f"two /joint_states stamps {d['wall']:.1f} s apart (rclpy, spun only then); plant "
                     f"{100 * u.cpu['plant']:.0f} % of a core, {u.thread_text('plant')}; controller "
                     f"{100 * u.cpu['controller']:.0f} % of a core, {u.thread_text('controller')}; "
                     f"machine {u.machine_text()}"])
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=60.0,
                    help="wall seconds of the 1 kHz graph's window (600: the 10-minute memory run)")
    ap.add_argument("--reps", type=int, default=200, help="setpoint steps of the latency graph (>= 200)")
    ap.add_argument("--ceiling-duration", type=float, default=20.0, help="wall seconds of each ceiling run")
    ap.add_argument("--ceiling-rtf", default=CEILING_RTFS,
                    help="comma-separated real-time factors of the ceiling runs (plant publishing every 1 ms of sim time)")
    default_out = ROOT / "bags" / "bench"
    ap.add_argument("--out", type=Path, default=default_out,
                    help="output directory (default: the table also to docs/results/graph.md, which the docs link to)")
    ap.add_argument("--parts", default="A,B,C,D",
                    help="which graphs to run (A: 1 kHz graph, B: latency, C: ceiling, D: lockstep)")
    ap.add_argument("--lockstep-duration", type=float, default=20.0, help="wall seconds of each lockstep run")
    a = ap.parse_args()
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST" or "ROS_DOMAIN_ID" not in os.environ:
        print("graph_bench: run me through scripts/loopback.sh (DDS on loopback, a domain of its own)",
              file=sys.stderr)
        return 2
    for exe in ("drill_plant", "drill_controller", "drill_spectrum", "drill_bag"):
        if not (BIN / exe).exists():
            print(f"graph_bench: {BIN / exe} is missing; run `make setup` first", file=sys.stderr)
            return 2
    out = a.out if a.out.is_absolute() else Path.cwd() / a.out
    logdir = out / "graph_logs"
    logdir.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    load_before = Path("/proc/loadavg").read_text().split()[0]
    # Each graph has an rclpy node of its own, created once the graph's nodes are ready.
    parts = a.parts.upper().split(",")
    A = graph_a(out, logdir, a.duration) if "A" in parts else None
    B = graph_b(logdir, a.reps) if "B" in parts else None
    C = ([graph_c(out, logdir, a.ceiling_duration, float(r), []) for r in a.ceiling_rtf.split(",")]
         if "C" in parts else None)
    D = [graph_d(logdir, a.lockstep_duration, r) for r in LOCKSTEP_RATES] if "D" in parts else None
    load_after = Path("/proc/loadavg").read_text().split()[0]

    rows = ((rows_a(A) if A else []) + (rows_b(B) if B else []) + (rows_c(C) if C else [])
            + (rows_d(D) if D else []))
    cmd = " ".join(shlex.quote(x) for x in [os.path.relpath(sys.executable, ROOT) if sys.executable.startswith(str(ROOT)) else sys.executable, *sys.argv])
    lines = [
        "# The ROS 2 graph at 1 kHz",
        "",
        f"Machine: {machine()}.  ",
        f"Binaries: {build_info()} (the build time is the drill_plant file's).  ",
        f"Command: `scripts/loopback.sh {cmd}`, {time.strftime('%Y-%m-%d %H:%M')}, "
        f"{time.monotonic() - started:.0f} s; 1-min load average {load_before} before, {load_after} after "
        "(other work on the machine shows up as jitter).  ",
        f"Graph A ({a.duration:g} s): drill_plant `{FIELD}` publish_rate {RATE:g} Hz, real_time_factor 1; "
        f"drill_controller (gain_scheduled, setpoint {SETPOINT:g} rad/s); drill_spectrum (defaults); "
        "`drill_bag record` (every drill stream); this rclpy subscriber. Graph B: the same plant, "
        "drill_controller open_loop, drill_spectrum. Ceiling: drill_plant and drill_bag alone. "
        "Lockstep: drill_plant (asked for 1000x) and drill_controller alone.  ",
        f"Logs: {rel(logdir)}/; graph A's raw samples: {rel(out / 'graph_1khz_samples.npz')}.",
        "",
        "| measurement | result | receiver / how |",
        "|---|---|---|",
        *("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows),
        "",
    ]
    text = "\n".join(lines)
    print(text)
    (out / "graph.md").write_text(text)
    log(f"written {rel(out / 'graph.md')}")
    # Only a whole run (all four graphs) replaces the published table.
    if sorted(parts) == ["A", "B", "C", "D"]:
        published = results.publish("graph.md", "bench", __spec__.name, text, out, default_out)
        if published:
            log(f"written {rel(published)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
