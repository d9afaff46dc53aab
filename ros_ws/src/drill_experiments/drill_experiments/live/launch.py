"""The one way the drill graph is started: `make up`, the demo, the graph tests, the benchmarks
and the soak all start their nodes through `Graph`, and users through `drill_launch`.

Each node is a process of its own, started as a user starts it (`drill_plant --ros-args
--params-file P -p NAME:=VALUE ...`), with its output in one log file, and supervised: a node
that exits is logged with its PID and exit status (or signal) and, with respawn on, started
again with the same arguments after `respawn_delay`; the other nodes keep running. That is what
the plant's watchdog needs: when the controller dies the plant goes on, reports `watchdog` on
/drill/safety and ramps the drive down, and a respawned controller takes over again.

The nodes run in a process group of their own, so a Ctrl-C in the terminal reaches only the
launcher, which then stops the nodes it started, by PID: SIGINT (their clean shutdown), a wait,
SIGKILL after `stop_timeout`. A node that exits while the launcher stops it is not respawned.

DDS stays on this machine: the nodes get the caller's ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE (LOCALHOST unless the caller chose otherwise). The launcher makes
no network namespace itself; scripts/loopback.sh and scripts/run_ros_tests.sh do.

Needs no ROS 2 Python: only the standard library."""

from __future__ import annotations

import argparse
import datetime
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, TextIO

from ..repo import ROOT

# What each node logs once every endpoint of its exists (drill_bag: `record`). A script that
# starts a node should wait for its line rather than for rclpy to see the node's endpoints:
# rclpy can miss, for good, an endpoint of a node that starts beside it (docs/graph.md, "Known issue"
# under "The ROS 2 graph").
READY_LINES = {"drill_plant": "plant ready:", "drill_controller": "ready (setpoint",
               "drill_spectrum": "spectrum ready", "drill_bag": "recording ",
               "drill_bridge": "station ready:"}

# The graph's nodes by the short names drill_launch and the tools use.
ROLES = {"plant": "drill_plant", "controller": "drill_controller", "spectrum": "drill_spectrum",
         "recorder": "drill_bag", "bridge": "drill_bridge"}
DEFAULT_NODES = ("plant", "controller", "spectrum")
# What --nodes may name: the graph and the operator station (the Foxglove bridge and web panel).
NODE_CHOICES = (*DEFAULT_NODES, "bridge")
DEFAULT_PARAMS = ROOT / "params" / "field.yaml"


def _default_stop_signals() -> None:
    """In the child before exec: SIGINT and SIGTERM at their default disposition. A launcher
    started in the background of a non-interactive shell (`drill_launch &` in a script, a CI
    runner) inherits SIGINT ignored, and exec keeps an ignored signal ignored, so without this
    the nodes could not be stopped cleanly (a shell node cannot even trap it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class GraphError(RuntimeError):
    """A node did not start, did not get ready, or exited."""


def default_bin_dir() -> Path:
    """DRILL_BIN if set, else the workspace's release build."""
    return Path(os.environ["DRILL_BIN"]) if os.environ.get("DRILL_BIN") else ROOT / "target" / "release"


def _value_text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


ParamsFiles = str | Path | Iterable[str | Path] | None


def params_files(files: ParamsFiles) -> list[str]:
    """One params file, several (applied in order, a later one overriding), or none."""
    if files is None:
        return []
    if isinstance(files, (str, Path)):
        return [str(files)]
    return [str(f) for f in files]


def ros_args(params_file: ParamsFiles = None, params: Mapping | Iterable = (),
             *extra: str) -> list[str]:
    """`--ros-args [--params-file P ...] [-p NAME:=VALUE ...] EXTRA...` for one node; with
    several files, each gets its `--params-file`, in order, as rcl applies them."""
    argv = ["--ros-args"]
    for f in params_files(params_file):
        argv += ["--params-file", f]
    items = params.items() if isinstance(params, Mapping) else params
    for name, value in items:
        argv += ["-p", f"{name}:={_value_text(value)}"]
    return argv + list(extra)


def describe_status(rc: int) -> str:
    """An exit status as the shell would say it: 'status 1' or 'signal SIGKILL'."""
    if rc < 0:
        try:
            return f"signal {signal.Signals(-rc).name}"
        except ValueError:
            return f"signal {-rc}"
    return f"status {rc}"


@dataclass
class Run:
    """One process of a node: the first start or a respawn."""
    popen: subprocess.Popen
    log_offset: int  # where this run's output starts in the node's log file
    started: float  # time.monotonic()
    killed: bool = False  # the launcher had to SIGKILL it after a stop signal

    @property
    def pid(self) -> int:
        return self.popen.pid


@dataclass
class Node:
    name: str
    exe: str
    argv: list[str]
    path: Path
    log: Path
    respawn: bool
    ready_line: str | None
    runs: list[Run] = field(default_factory=list)
    wanted: bool = True  # False once stopped on purpose: its exit is then not respawned
    pending: bool = False  # exited, a respawn is scheduled

    @property
    def run(self) -> Run:
        return self.runs[-1]


@dataclass
class Event:
    t: float  # time.monotonic()
    kind: str  # start, exit, respawn, stop
    name: str
    pid: int
    returncode: int | None = None


ECHO_LOCK = threading.Lock()


def _stderr_log(msg: str) -> None:
    with ECHO_LOCK:
        sys.stderr.write(f"drill_launch: {msg}\n")
        sys.stderr.flush()


class Graph:
    """Node processes started, supervised and stopped together.

    `start(name, exe, *argv)` starts `bin_dir/exe` with `argv` (the node's whole command line
    after the executable) and returns its Popen; `start_node(role, ...)` does the same for a
    node of the graph with its `--ros-args`. Node output goes to `logdir/LABEL-NAME.log`
    (`NAME.log` without a label), appended to across respawns, and also, line by line with a
    `[NAME]` prefix, to `echo` if one is given. Events (start, exit with PID and status,
    respawn, stop) go to `log` and to `self.events`."""

    def __init__(self, logdir: str | Path | None = None, label: str = "", *,
                 bin_dir: str | Path | None = None, respawn: bool = False,
                 respawn_delay: float = 1.0, stop_timeout: float = 10.0,
                 echo: TextIO | None = None, log: Callable[[str], None] = _stderr_log,
                 env: Mapping[str, str] | None = None, cwd: str | Path = ROOT):
        if logdir is None:
            import tempfile
            logdir = tempfile.mkdtemp(prefix="drill_launch-")
        self.logdir = Path(logdir)
        self.logdir.mkdir(parents=True, exist_ok=True)
        self.label = label
        self.bin_dir = Path(bin_dir) if bin_dir is not None else default_bin_dir()
        self.respawn, self.respawn_delay, self.stop_timeout = respawn, respawn_delay, stop_timeout
        self.echo, self._log, self.cwd = echo, log, Path(cwd)
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        self.nodes: dict[str, Node] = {}
        self.events: list[Event] = []
        self._lock = threading.RLock()
        self._closing = threading.Event()
        self._threads: list[threading.Thread] = []

    # -- starting ------------------------------------------------------------------------------

    def start(self, name: str, exe: str, *argv: str, respawn: bool | None = None,
              ready_line: str | None = None) -> subprocess.Popen:
        """Starts `exe` (a name under bin_dir, or a path) as node `name`; does not wait for it.
        `respawn` overrides the graph's setting for this node; `ready_line` the line
        `wait_ready` looks for (READY_LINES by default)."""
        with self._lock:
            if name in self.nodes:
                old = self.nodes[name]
                if old.wanted and old.run.popen.poll() is None:
                    raise GraphError(f"{name} is already running (pid {old.run.pid})")
                old.wanted = False  # a respawn of the old one, if pending, is off
            path = Path(exe) if os.sep in exe and Path(exe).is_absolute() else self.bin_dir / exe
            if not path.is_file():
                raise GraphError(f"{path} is missing; build it first (`make setup`)")
            base = Path(exe).name
            if ready_line is None and (base != "drill_bag" or (argv and argv[0] == "record")):
                ready_line = READY_LINES.get(base)
            logname = f"{self.label}-{name}.log" if self.label else f"{name}.log"
            node = Node(name=name, exe=exe, argv=list(argv), path=path, log=self.logdir / logname,
                        respawn=self.respawn if respawn is None else respawn, ready_line=ready_line)
            node.log.write_bytes(b"")
            self.nodes[name] = node
            run = self._spawn(node)
            self._event("start", node, run, f"{name} started (pid {run.pid}): {self._cmdline(node)}")
            return run.popen

    def start_node(self, role: str, params_file: ParamsFiles = None,
                   params: Mapping | Iterable = (), *, name: str | None = None,
                   record_dir: str | Path | None = None, topics: Iterable[str] = (),
                   extra_ros_args: Iterable[str] = (), respawn: bool | None = None) -> subprocess.Popen:
        """Starts a node of the graph by role (plant, controller, spectrum, recorder) with its
        params files and `-p` overrides; the recorder needs `record_dir` (and takes `topics`,
        default every drill stream)."""
        if role not in ROLES:
            raise GraphError(f"unknown node {role!r} (one of {', '.join(ROLES)})")
        exe = ROLES[role]
        if role == "recorder":
            if record_dir is None:
                raise GraphError("the recorder needs a folder to record into")
            argv = ["record", "-o", str(record_dir), *topics]
            extra = list(extra_ros_args)
            if params or params_file or extra:
                argv += ros_args(params_file, params, *extra)
        else:
            argv = ros_args(params_file, params, *extra_ros_args)
        return self.start(name or role, exe, *argv, respawn=respawn)

    def _cmdline(self, node: Node) -> str:
        return " ".join(shlex.quote(x) for x in [node.exe, *node.argv])

    def _spawn(self, node: Node) -> Run:
        """Starts one process of `node` (lock held)."""
        offset = node.log.stat().st_size if node.log.exists() else 0
        with node.log.open("ab") as logf:
            stdout = subprocess.PIPE if self.echo is not None else logf
            popen = subprocess.Popen([str(node.path), *node.argv], cwd=self.cwd, env=self.env,
                                     stdin=subprocess.DEVNULL, stdout=stdout, stderr=subprocess.STDOUT,
                                     start_new_session=True, preexec_fn=_default_stop_signals)
        run = Run(popen=popen, log_offset=offset, started=time.monotonic())
        node.runs.append(run)
        node.pending = False
        if self.echo is not None:
            self._thread(self._tee, node, run)
        self._thread(self._watch, node, run)
        return run

    def _thread(self, fn, *args) -> None:
        t = threading.Thread(target=fn, args=args, daemon=True, name=f"drill_launch-{fn.__name__}")
        self._threads.append(t)
        t.start()

    def _tee(self, node: Node, run: Run) -> None:
        """Copies a run's output to its log file and, prefixed, to `echo`."""
        with node.log.open("ab") as logf:
            for line in run.popen.stdout:
                logf.write(line)
                logf.flush()
                text = line.decode(errors="replace").rstrip("\n")
                with ECHO_LOCK:  # one write per line, so lines of different nodes do not mix
                    self.echo.write(f"[{node.name}] {text}\n")
                    self.echo.flush()
        run.popen.stdout.close()

    def _watch(self, node: Node, run: Run) -> None:
        """Waits for a run to end; logs it and, when it was not stopped, respawns the node."""
        rc = run.popen.wait()
        with self._lock:
            stopped = not node.wanted or self._closing.is_set()
            again = not stopped and node.respawn
            if stopped:
                kind, what = "stop", "stopped"
            else:
                kind, what = "exit", "exited"
            note = (f"; respawning in {self.respawn_delay:g} s" if again
                    else "" if stopped else "; not respawned, the other nodes keep running")
            self._event(kind, node, run, f"{node.name} (pid {run.pid}) {what} with {describe_status(rc)}{note}",
                        returncode=rc)
            node.pending = again
        if not again:
            return
        if self._closing.wait(self.respawn_delay):
            return
        with self._lock:
            if not node.wanted or self._closing.is_set() or node.run is not run:
                node.pending = False
                return
            with node.log.open("ab") as logf:
                logf.write(f"--- drill_launch: respawn {len(node.runs)} of {node.name} ---\n".encode())
            new = self._spawn(node)
            self._event("respawn", node, new, f"{node.name} respawned (pid {new.pid}, restart {len(node.runs) - 1})")

    def _event(self, kind: str, node: Node, run: Run, msg: str, returncode: int | None = None) -> None:
        self.events.append(Event(time.monotonic(), kind, node.name, run.pid, returncode))
        if self._log is not None:
            self._log(msg)

    # -- looking at it -------------------------------------------------------------------------

    @property
    def procs(self) -> dict[str, subprocess.Popen]:
        """Each node's current (latest) process."""
        with self._lock:
            return {n: node.run.popen for n, node in self.nodes.items()}

    def pid(self, name: str) -> int:
        return self.nodes[name].run.pid

    def log(self, name: str) -> str:
        """The node's log, every run of it."""
        return self.nodes[name].log.read_text(errors="replace")

    def run_log(self, name: str) -> str:
        """The output of the node's current run only."""
        node = self.nodes[name]
        with node.log.open("rb") as f:
            f.seek(node.run.log_offset)
            return f.read().decode(errors="replace")

    def is_ready(self, name: str) -> bool:
        """The node's current run has logged its ready line (or is running, if it has none)."""
        node = self.nodes[name]
        if node.ready_line is None:
            return node.run.popen.poll() is None
        return node.ready_line in self.run_log(name)

    def ready_text(self, name: str) -> str:
        """The rest of the line on which the node's current run logged its ready line (the
        station's URLs, say), or '' before it has."""
        line = self.nodes[name].ready_line or ""
        for text in self.run_log(name).splitlines():
            if line and line in text:
                return text[text.index(line):].strip()
        return ""

    def running(self) -> list[str]:
        """Nodes whose process runs or whose respawn is pending."""
        with self._lock:
            return [n for n, node in self.nodes.items()
                    if node.wanted and (node.run.popen.poll() is None or node.pending)]

    def check_alive(self) -> None:
        """Raises if a node the graph did not stop has exited."""
        for name, node in list(self.nodes.items()):
            rc = node.run.popen.poll()
            if node.wanted and rc is not None:
                raise GraphError(f"{name} (pid {node.run.pid}) exited with {describe_status(rc)}:\n"
                                 f"{self.log(name)[-2000:]}")

    def wait_ready(self, timeout: float = 60.0, *, names: Iterable[str] | None = None,
                   cancel: threading.Event | None = None) -> bool:
        """Waits until each node (all by default) has logged its ready line. Create an rclpy
        node after this: rclpy joining while a node still creates its endpoints can miss some
        of them for good (READY_LINES). A node that exits first raises, unless it is to be
        respawned (its next run may get ready). Returns False if `cancel` was set first."""
        end = time.monotonic() + timeout
        waiting = list(self.nodes) if names is None else list(names)
        while waiting:
            if cancel is not None and cancel.is_set():
                return False
            waiting = [n for n in waiting if not self.is_ready(n)]
            for n in waiting:
                node = self.nodes[n]
                rc = node.run.popen.poll()
                if rc is not None and not (node.respawn and node.wanted):
                    raise GraphError(f"{n} (pid {node.run.pid}) exited with {describe_status(rc)} before it "
                                     f"was ready:\n{self.log(n)[-2000:]}")
            if waiting and time.monotonic() > end:
                raise GraphError(f"not ready within {timeout:g} s: " + ", ".join(
                    f"{n} (no '{self.nodes[n].ready_line}' in {self.nodes[n].log})" for n in waiting))
            if waiting:
                time.sleep(0.02)  # polling the log files for a line, not waiting out a race
        return True

    def wait_respawned(self, name: str, old_pid: int, timeout: float = 30.0) -> int:
        """Waits until node `name` runs a process other than `old_pid`; returns its PID. Read
        under the supervisor's lock, which it holds from the spawn to the respawn event, so the
        event is logged by the time this returns."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                run = self.nodes[name].run
            if run.pid != old_pid and run.popen.poll() is None:
                return run.pid
            time.sleep(0.02)  # polling the supervisor's state
        raise GraphError(f"{name} was not respawned within {timeout:g} s (old pid {old_pid})")

    # -- stopping ------------------------------------------------------------------------------

    def _signal(self, node: Node, sig: int) -> None:
        p = node.run.popen
        if p.poll() is None:
            try:
                p.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, name: str, sig: int = signal.SIGINT, timeout: float | None = None) -> int:
        """Stops one node by its PID (no respawn): `sig`, a wait, SIGKILL after `timeout`;
        returns its exit status."""
        timeout = self.stop_timeout if timeout is None else timeout
        with self._lock:
            node = self.nodes[name]
            node.wanted = False
            node.pending = False
            self._signal(node, sig)
        return self._reap(node, time.monotonic() + timeout)

    def _reap(self, node: Node, deadline: float) -> int:
        run = node.run
        try:
            return run.popen.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            if self._log is not None:
                self._log(f"{node.name} (pid {run.pid}) did not stop within its stop timeout; SIGKILL")
            run.killed = True
            run.popen.kill()
            return run.popen.wait()

    def close(self, timeout: float | None = None) -> None:
        """Stops every node: SIGINT to each by PID, then a wait, then SIGKILL to what is left."""
        timeout = self.stop_timeout if timeout is None else timeout
        with self._lock:
            self._closing.set()
            nodes = list(self.nodes.values())
            for node in nodes:
                node.wanted = False
                node.pending = False
                self._signal(node, signal.SIGINT)
        deadline = time.monotonic() + timeout
        for node in nodes:
            self._reap(node, deadline)
        for t in self._threads:
            t.join(5.0)

    def __enter__(self) -> "Graph":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# -- drill_launch ----------------------------------------------------------------------------

def parse_overrides(items: Iterable[str], roles: Iterable[str]) -> dict[str, list[tuple[str, str]]]:
    """`NODE:NAME=VALUE` (or `NODE:NAME:=VALUE`) -> {node: [(name, value)]}."""
    out: dict[str, list[tuple[str, str]]] = {}
    roles = list(roles)
    for item in items:
        node, sep, rest = item.partition(":")
        if not sep or not rest:
            raise ValueError(f"-p {item!r}: expected NODE:NAME=VALUE (NODE one of {', '.join(roles)})")
        if node not in roles:
            raise ValueError(f"-p {item!r}: no node {node!r} in this graph (one of {', '.join(roles)})")
        name, sep, value = rest.partition(":=") if ":=" in rest else rest.partition("=")
        if not sep or not name:
            raise ValueError(f"-p {item!r}: expected NODE:NAME=VALUE")
        out.setdefault(node, []).append((name, value))
    return out


def default_log_dir() -> Path:
    """Where ROS 2 puts its logs (ROS_LOG_DIR, else ROS_HOME/log, else ~/.ros/log), one folder
    per launch."""
    base = os.environ.get("ROS_LOG_DIR") or str(Path(os.environ.get("ROS_HOME", Path.home() / ".ros")) / "log")
    stamp = datetime.datetime.now().strftime("%Y-%m-%d-%H-%M-%S")
    return Path(base) / f"drill_launch-{stamp}-{os.getpid()}"


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="drill_launch",
        description="Starts the drill graph (plant, controller, spectrum; a recorder with --record), "
                    "supervises it until Ctrl-C (or SIGTERM), then stops each node by its PID. A node "
                    "that exits is logged; with --respawn it is started again, the others keep running. "
                    "With a COMMAND after `--`, runs it once the graph is ready and stops the graph when "
                    "it ends (exit status: the command's).",
        epilog="examples: drill_launch --params params/lab_rig.yaml --respawn -p plant:node.real_time_factor=5; "
               "the rig as built: drill_launch --params params/lab_rig.yaml --params params/lab_rig_as_built.yaml")
    ap.add_argument("--params", type=Path, action="append", metavar="FILE",
                    help="ROS 2 parameters file for every node; repeat it to apply several in order, a "
                         f"later one overriding (default: {DEFAULT_PARAMS.relative_to(ROOT)})")
    ap.add_argument("--nodes", default=",".join(DEFAULT_NODES),
                    help="comma-separated nodes to start, of plant, controller, spectrum and bridge "
                         "(the operator station: web panel and Foxglove bridge) (default: %(default)s)")
    ap.add_argument("--record", type=Path, metavar="DIR",
                    help="also run `drill_bag record -o DIR` (every drill stream); DIR must not exist")
    ap.add_argument("--respawn", action="store_true",
                    help="start a node again when it exits (not the recorder: its folder exists by then)")
    ap.add_argument("--respawn-delay", type=float, default=1.0, metavar="S",
                    help="seconds between a node's exit and its respawn (default: %(default)s)")
    ap.add_argument("-p", dest="overrides", action="append", default=[], metavar="NODE:NAME=VALUE",
                    help="a parameter of one node, e.g. plant:node.real_time_factor=5 (repeatable)")
    ap.add_argument("--log-dir", type=Path, help="node logs (default: a new folder under ~/.ros/log)")
    ap.add_argument("--log-prefix", default="", help="log files are PREFIX-NODE.log (default: NODE.log)")
    ap.add_argument("--bin", type=Path, help=f"folder of the node binaries (default: {default_bin_dir()})")
    ap.add_argument("--no-echo", action="store_true", help="node output to the log files only, not to stdout")
    ap.add_argument("--ready-timeout", type=float, default=60.0, metavar="S",
                    help="seconds to wait for every node's ready line (default: %(default)s)")
    ap.add_argument("--stop-timeout", type=float, default=10.0, metavar="S",
                    help="seconds a node has to exit on SIGINT before SIGKILL (default: %(default)s)")
    ap.add_argument("command", nargs=argparse.REMAINDER,
                    help="-- COMMAND [ARG...]: run it against the ready graph, then stop the graph")
    a = ap.parse_args(argv)
    a.node_list = [n.strip() for n in a.nodes.split(",") if n.strip()]
    bad = [n for n in a.node_list if n not in NODE_CHOICES]
    if bad or not a.node_list:
        ap.error(f"--nodes: {', '.join(bad) or 'none'}: choose from {', '.join(NODE_CHOICES)}")
    if a.record is not None:
        a.node_list.append("recorder")
    a.params = a.params or [DEFAULT_PARAMS]
    missing = [str(f) for f in a.params if not f.is_file()]
    if missing:
        ap.error(f"--params: no parameters file {', '.join(missing)}")
    if a.record is not None and a.record.exists():
        ap.error(f"--record: {a.record} exists (drill_bag writes a new folder)")
    if a.command and a.command[0] == "--":
        a.command = a.command[1:]
    try:
        a.params_of = parse_overrides(a.overrides, a.node_list)
    except ValueError as e:
        ap.error(str(e))
    return a


def main(argv=None) -> int:
    a = parse_args(argv)
    stop = threading.Event()
    got: list[int] = []

    def on_signal(sig, _frame):
        got.append(sig)
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    def say(msg: str) -> None:
        with ECHO_LOCK:
            sys.stdout.write(f"drill_launch: {msg}\n")
            sys.stdout.flush()

    logdir = a.log_dir or default_log_dir()
    say(f"{', '.join(a.node_list)} with {' + '.join(map(str, a.params))} on ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}, "
        f"discovery {os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')}; respawn "
        f"{'on' if a.respawn else 'off'}; logs in {logdir}; Ctrl-C stops them")
    g = Graph(logdir, a.log_prefix, bin_dir=a.bin, respawn=a.respawn, respawn_delay=a.respawn_delay,
              stop_timeout=a.stop_timeout, echo=None if a.no_echo else sys.stdout, log=say)
    rc = 0
    try:
        rc = _run(a, g, stop, got, say)
    except GraphError as e:
        say(str(e))
        rc = 1
    finally:
        if g.nodes:
            say("stopping " + (", ".join(g.running()) or "nothing (no node runs)"))
            g.close()
            failed = [n for n, p in g.procs.items() if p.returncode not in (0, None)]
            if failed and not a.command:
                rc = rc or 1
            say("stopped; " + ", ".join(f"{n} {describe_status(p.returncode)}" for n, p in g.procs.items()))
    return rc


def _run(a: argparse.Namespace, g: Graph, stop: threading.Event, got: list[int], say) -> int:
    """drill_launch's work between start and stop; returns its exit status."""
    rc = 0
    for role in a.node_list:
        # The recorder gets no params file: it declares none of the nodes' parameters.
        g.start_node(role, None if role == "recorder" else a.params, a.params_of.get(role, ()),
                     record_dir=a.record, respawn=False if role == "recorder" else None)
    try:
        ready = g.wait_ready(timeout=a.ready_timeout, cancel=stop)
    except GraphError as e:
        say(str(e).splitlines()[0])
        ready = False
    if ready:
        say("every node is ready")
        if "bridge" in a.node_list:
            say(g.ready_text("bridge").replace("station ready:", "operator station:"))
    if a.command:
        if not ready:
            say(f"not running {a.command[0]}: the graph is not ready")
            return 1
        say(f"running {' '.join(shlex.quote(x) for x in a.command)}")
        cmd = subprocess.Popen(a.command)
        while cmd.poll() is None and not stop.wait(0.2):
            pass
        if cmd.poll() is None:
            # A Ctrl-C in the terminal reached the command as well; a SIGTERM or a signal
            # sent to this process alone did not.
            if got[-1] != signal.SIGINT:
                cmd.send_signal(got[-1])
            try:
                cmd.wait(a.stop_timeout)
            except subprocess.TimeoutExpired:
                say(f"{a.command[0]} (pid {cmd.pid}) is still running; SIGINT")
                cmd.send_signal(signal.SIGINT)
                try:
                    cmd.wait(a.stop_timeout)
                except subprocess.TimeoutExpired:
                    cmd.kill()
        rc = cmd.wait()
        say(f"{a.command[0]} exited with {describe_status(rc)}")
        rc = rc if rc >= 0 else 128 - rc
    else:
        # Until Ctrl-C, or until no node runs and none is to be respawned.
        while not stop.wait(0.5):
            if not g.running():
                say("no node is running any more")
                rc = 1
                break
    return rc


if __name__ == "__main__":
    sys.exit(main())
