"""Studies spread over a Dask cluster: `python -m drill_experiments.study map|sweep|tune ...`
computes the simulations of `drill_sim map`, `drill_sim sweep` or `drill_sim tune` on Dask
workers and writes what drill_sim writes for the same arguments.

A LocalCluster of --workers processes by default (one thread each: a task is one core's work),
or the scheduler at --scheduler for a real cluster. A task that raises is retried (--retries),
and a task whose worker dies is rescheduled by Dask on another worker; a task that still fails
is reported with its inputs and nothing is written (exit status 1), so no result is ever
dropped silently. Every task is the core's own evaluation, so the output does not depend on
how many workers computed it.

map: the cells go out in tasks of several cells (--cells-per-task; by default enough tasks for
about eight per worker), because a Dask task costs its scheduler, client and nanny some
milliseconds of CPU, a third of what a field cell costs to simulate. A task holds whole
setpoints where it can and settles each setpoint's unloaded start-up itself, once, as drill_sim
map does; a setpoint whose cells fill more than one task settles in a task of its own that those
tasks wait for. A cell that raises is kept apart from the rest of its task: the others' rows
stand, and the cell alone goes out again, as a task of its own, up to --retries times. A task
whose worker dies is rescheduled by Dask, so a lost worker costs the cells of the task it was
running, which run again (with --cells-per-task 1, only its cell). The CSV is
`drill_sim map --no-png`'s.

sweep: one task per run (speed x brake mode); the CSV is `drill_sim sweep`'s.

tune: the core runs the tune's steps in this process (drill_core.Tune) and hands each step's
independent simulations to Dask as one batch: the linear design's score, then per breakpoint
and pass every candidate's score over the grid (one task each, both starts), then the check,
one task per start (the stiff PI and the schedule over that start's grid); on a speed-loop rig,
per speed every run of every candidate and of the open loop, then every case of the check, one
run a task. A breakpoint's candidates start from the schedule the breakpoint before chose, so
those batches run one after another. A candidate's score is one task: it sums its cells in
order on the worker, and spreading its cells too would need each cell sent back whole. The rig's speeds do not depend on
one another, but each is still one batch, so that drill_sim tune prints each speed's line as it
is found; the end of each batch leaves workers idle. The lines printed are
`drill_sim tune`'s, byte for byte, on standard output once the tune is done (so a tune that
fails prints none); the study's own timing goes to standard error.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from pathlib import Path

import drill_core

# For tests: the first task to start on a worker ends that worker's process (once per marker
# file), as a machine lost mid-study would; and every task at one setpoint (rad/s; a sweep's
# speed in rpm) raises, as a task that fails on every try would.
CRASH_ONCE = "DRILL_STUDY_CRASH_ONCE"
FAIL_AT = "DRILL_STUDY_FAIL_SETPOINT"


def grid(text: str) -> list[float]:
    """START:STOP:COUNT (both ends included) or a comma list, with drill_sim's arithmetic, so
    that the values are its values to the last bit."""
    if ":" not in text:
        return [float(v) for v in text.split(",")]
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError("expected START:STOP:COUNT or a comma list")
    a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    if n < 1 or (n == 1 and a != b) or (n > 1 and b <= a):
        raise argparse.ArgumentTypeError(f"'{text}': need COUNT >= 1 and STOP > START (START = STOP for 1)")
    return [a] if n == 1 else [b if i == n - 1 else a + (b - a) * i / (n - 1) for i in range(n)]


def comma_list(text: str) -> list[float]:
    """A comma list of numbers, as drill_sim tune's list flags take them."""
    return [float(v) for v in text.split(",")]


def overrides(pairs: list[str]) -> dict[str, str]:
    out = {}
    for kv in pairs:
        name, sep, value = kv.partition("=")
        if not sep:
            raise SystemExit(f"study: -p '{kv}': expected NAME=VALUE")
        out[name.strip()] = value
    return out


def _faults(setpoints, what: str) -> None:
    """The test hooks above, at the start of a task that simulates `setpoints`."""
    marker = os.environ.get(CRASH_ONCE)
    if marker:
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.close(fd)
            os._exit(17)
    fail = os.environ.get(FAIL_AT)
    if fail and float(fail) in setpoints:
        raise RuntimeError(f"{FAIL_AT}={float(fail)}: this {what} fails on purpose")


@contextlib.contextmanager
def _cluster(a: argparse.Namespace):
    """A client of --scheduler or of a LocalCluster bound to loopback; yields it, where it
    runs and how long it took to come up, and closes what it started."""
    import dask
    from dask.distributed import Client, LocalCluster

    # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which hands every freed run's
    # sample buffer back to the kernel and faults it in again on the next run: a tune's job ran
    # about 30 % slower so. Without it glibc keeps its own adaptive threshold. (The nanny also
    # restarts a lost worker with this environment, so it holds while the cluster is up.)
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    started = time.perf_counter()
    cluster = None
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
        if a.scheduler:
            client = Client(a.scheduler)
            where = f"the scheduler at {a.scheduler}"
        else:
            cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=40)
            client = Client(cluster)
            where = f"a LocalCluster of {a.workers} worker(s)"
        try:
            yield client, where, time.perf_counter() - started
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def _collect(futures: list, inputs: list, bar, size=lambda _: 1) -> tuple[list, list]:
    """Every future's result in the order of `inputs` (a failed one's exception in its place),
    and the (input, exception) of each that failed, as they finish; the bar moves by `size` of
    each input."""
    from dask.distributed import as_completed

    index = {f.key: k for k, f in enumerate(futures)}
    results: list = [None] * len(futures)
    failed = []
    for f in as_completed(futures):
        k = index[f.key]
        if f.status == "finished":
            results[k] = f.result()
        else:
            results[k] = f.exception()
            failed.append((inputs[k], results[k]))
        bar.update(size(inputs[k]))
    return results, failed


def _bar(a: argparse.Namespace, total: int, unit: str):
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, disable=a.no_progress, file=sys.stderr)


def _stem(a: argparse.Namespace) -> str:
    return "+".join(Path(p).stem for p in a.params) or "defaults"


def _report(failed: list, describe, retries: int) -> None:
    for inputs, err in failed:
        print(f"study: {describe(inputs)} failed after {retries} retries: {err!r}", file=sys.stderr)


def _workers(client) -> int:
    return len(client.scheduler_info()["workers"])


def _settle(common: dict, setpoint: float) -> tuple[bool, float]:
    c = dict(common)
    for key in ("start", "transient", "window"):
        c.pop(key)
    params_file = c.pop("params_file")
    return drill_core.map_settle(params_file, setpoint=setpoint, **c)


def _cells(common: dict, items: list[tuple]) -> list:
    """One map task: for each (setpoint, its cells, its settle or None), the setpoint settled
    here if no settle came with it, then each cell's row, or the exception that cell raised."""
    _faults([], "task")
    c = dict(common)
    params_file = c.pop("params_file")
    out = []
    for setpoint, cells, settle in items:
        try:
            settle = settle if settle is not None else _settle(common, setpoint)
        except Exception as e:  # each of its cells reports the settle's error
            out += [e] * len(cells)
            continue
        for _, sp, mu, wob, brake in cells:
            try:
                _faults([sp], "cell")
                out.append(drill_core.map_cell(params_file, setpoint=sp, mu=mu, wob=wob, brake_force=brake,
                                               settle=settle, **c)["row"])
            except Exception as e:
                out.append(e)
    return out


def map_tasks(cells: list[tuple], workers: int, per_task: int | None) -> tuple[list[list[tuple]], set[int]]:
    """The cells cut into tasks of at most `per_task` cells (default: about eight tasks per
    worker): each task a list of (setpoint index, its cells in map order), whole setpoints merged,
    a setpoint with more cells than a task holds split; and the setpoints that were split, which
    settle in a task of their own."""
    by_setpoint: dict[int, list[tuple]] = {}
    for c in cells:
        by_setpoint.setdefault(c[0], []).append(c)
    size = per_task or max(1, math.ceil(len(cells) / (8 * max(1, workers))))
    tasks, split, current, filled = [], set(), [], 0
    for i, group in by_setpoint.items():
        if len(group) > size:
            split.add(i)
            tasks += [[(i, group[k:k + size])] for k in range(0, len(group), size)]
            continue
        if current and filled + len(group) > size:
            tasks.append(current)
            current, filled = [], 0
        current.append((i, group))
        filled += len(group)
    if current:
        tasks.append(current)
    return tasks, split


def map_cmd(a: argparse.Namespace) -> int:
    common = dict(params_file=[str(p) for p in a.params], controller=a.controller, start=a.start,
                  transient=a.transient, window=a.window, settle_horizon=a.settle_horizon,
                  wob_regulation=a.wob_regulation, observer=a.observer, params=overrides(a.param) or None)
    plan_args = {k: v for k, v in common.items() if k != "params_file"}
    try:
        plan = drill_core.map_plan(common["params_file"], setpoints=a.setpoints, mu=a.mu, wob=a.wob,
                                   brake_force=a.brake_force, **plan_args)
    except ValueError as e:  # the parameters' own error, with the flag or file and line
        print(f"study: error: {e}", file=sys.stderr)
        return 2
    if a.cells_per_task is not None and a.cells_per_task < 1:
        print("study: error: --cells-per-task must be at least 1", file=sys.stderr)
        return 2
    cells = [tuple(c) for c in plan["cells"]]
    name = f"map_{_stem(a)}_{plan['controller']}{'_rest' if a.start == 'rest' else ''}.csv"
    describe = lambda c: f"cell setpoint {c[1]} rad/s, mu {c[2]}, wob {c[3]} N, brake {c[4]} N"  # noqa: E731

    def gather(client, bar) -> tuple[list, list, str]:
        tasks, split = map_tasks(cells, _workers(client), a.cells_per_task)
        setpoint = {c[0]: c[1] for c in cells}
        settles = {i: client.submit(_settle, common, setpoint[i], retries=a.retries, pure=False)
                   for i in sorted(split)}
        futures = [client.submit(_cells, common, [(setpoint[i], group, settles.get(i)) for i, group in task],
                                 pure=False) for task in tasks]
        got: dict[tuple, object] = {}
        outs, _ = _collect(futures, tasks, bar, size=lambda t: sum(len(g) for _, g in t))
        for task, out in zip(tasks, outs):
            group = [c for _, g in task for c in g]
            # A task that failed whole (its worker kept dying) hands each cell its error.
            got.update(zip(group, out if isinstance(out, list) else [out] * len(group)))
        again = [c for c in cells if not isinstance(got[c], str)]
        if again and a.retries > 0:
            bar.total += len(again)
            retry = [client.submit(_cells, common, [(c[1], [c], settles.get(c[0]))], retries=a.retries - 1,
                                   pure=False) for c in again]
            outs, _ = _collect(retry, again, bar)
            got.update((c, out[0] if isinstance(out, list) else out) for c, out in zip(again, outs))
        failed = [(c, got[c]) for c in cells if not isinstance(got[c], str)]
        return [got[c] for c in cells], failed, f", {len(tasks)} tasks"

    return _csv_study(a, "map", "cell", cells, gather, describe, name, plan["comments"], drill_core.MAP_COLUMNS)


def _csv_study(a: argparse.Namespace, kind: str, unit: str, items: list, gather, describe,
               name: str, comments: list[str], columns: list[str]) -> int:
    """The items computed on the cluster, with a progress bar, into the CSV drill_sim writes, or,
    if any still failed, a report of each with its inputs and no CSV. `gather(client, bar)`
    submits them and returns (their rows in the items' order, the (item, exception) of each that
    failed, a note for the summary line). Returns the exit status."""
    with _cluster(a) as (client, where, up):
        t0 = time.perf_counter()
        with _bar(a, len(items), unit) as bar:
            rows, failed, note = gather(client, bar)
        wall = time.perf_counter() - t0
        workers = _workers(client)
    if failed:
        _report(failed, describe, a.retries)
        print(f"study: {len(failed)} of {len(items)} {unit}s failed; no {kind} written", file=sys.stderr)
        return 1
    _write(a.out / name, comments, columns, rows)
    print(f"study {kind} {name}: {len(items)} {unit}s in {wall:.2f} s on {where} ({workers} at the end), "
          f"{len(items) / wall:.1f} {unit}s/s{note}; cluster up in {up:.2f} s")
    return 0


def _write(path: Path, comments: list[str], columns: list[str], rows: list[str]) -> None:
    """The CSV as drill_sim writes it: `# ` comments, the header, the rows."""
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "".join(f"# {c}\n" for c in comments) + ",".join(columns) + "\n"
    path.write_text(text + "".join(r + "\n" for r in rows))


def _sweep_case(files: list[str], opts: dict, case: tuple[float, str]) -> str:
    rpm, brake = case
    _faults([rpm], "case")
    return drill_core.sweep_case(files, rpm=rpm, brake=brake, **opts)["row"]


def sweep_cmd(a: argparse.Namespace) -> int:
    files = [str(p) for p in a.params]
    given = dict(controller=a.controller, brake_force=a.brake_force, brake_at=a.brake_at, ramp_time=a.ramp_time,
                 duration=a.duration, window_from=a.window_from, sample_rate=a.sample_rate, dt=a.dt,
                 integrator=a.integrator, params=overrides(a.param) or None)
    opts = {k: v for k, v in given.items() if v is not None}
    try:
        plan = drill_core.sweep_plan(files, **opts, **({"rpm": a.rpm} if a.rpm else {}))
    except ValueError as e:
        print(f"study: error: {e}", file=sys.stderr)
        return 2
    cases = plan["cases"]
    def gather(client, bar) -> tuple[list, list, str]:
        futures = [client.submit(_sweep_case, files, opts, c, retries=a.retries, pure=False) for c in cases]
        return (*_collect(futures, cases, bar), "")

    return _csv_study(a, "sweep", "case", cases, gather,
                      lambda c: f"case rpm {c[0]}, brake {c[1]}",
                      f"sweep_{_stem(a)}_{plan['controller']}.csv", plan["comments"], drill_core.SWEEP_COLUMNS)


def _tune_job(files: list[str], opts: dict, setpoints: list[float], job: tuple) -> tuple:
    _faults([job[2][0]] if job[0] == "case" else setpoints, "job")
    return drill_core.Tune(files, **opts).job(job)


def _describe_job(job: tuple) -> str:
    kind, (mode, _, _, breakpoints, kp, ki, kd, *_), *rest = job
    what = f"tune job {kind}, controller {mode}, schedule breakpoints {breakpoints} kp {kp} ki {ki} kd {kd}"
    if kind == "check":
        return f"{what}, start {rest[0]}"
    if kind == "case":
        w, force, ramp = rest[0]
        return f"{what}, case {w} rad/s, brake {force} N {'sudden' if ramp is None else f'ramped over {ramp} s'}"
    return what


class _StepFailed(Exception):
    def __init__(self, failed: list, jobs: int):
        super().__init__(f"{len(failed)} of {jobs} jobs failed")
        self.failed, self.jobs = failed, jobs


def tune_cmd(a: argparse.Namespace) -> int:
    files = [str(p) for p in a.params]
    given = dict(mu=a.mu, setpoints=a.setpoints, derivative_filter=a.derivative_filter, no_verify=a.no_verify,
                 check_only=a.check_only, refine=a.refine, passes=a.passes, brake_forces=a.brake_forces,
                 ramp_time=a.ramp_time, hold_out=a.hold_out, brake_at=a.brake_at, duration=a.duration,
                 kp=a.kp, ki=a.ki, params=overrides(a.param) or None)
    opts = {k: v for k, v in given.items() if v is not None}
    try:
        tune = drill_core.Tune(files, **opts)
    except ValueError as e:
        print(f"study: error: {e}", file=sys.stderr)
        return 2
    lines: list[str] = []
    with _cluster(a) as (client, where, up), _bar(a, 0, "job") as bar:
        t0 = time.perf_counter()
        jobs = 0

        def evaluate(batch: list[tuple]) -> list[tuple]:
            nonlocal jobs
            jobs += len(batch)
            bar.total += len(batch)
            bar.refresh()
            futures = [client.submit(_tune_job, files, opts, tune.setpoints, j, retries=a.retries, pure=False)
                       for j in batch]
            results, failed = _collect(futures, batch, bar)
            if failed:
                raise _StepFailed(failed, len(batch))
            return results

        try:
            tune.run(evaluate, lines.append)
        except _StepFailed as e:
            _report(e.failed, _describe_job, a.retries)
            print(f"study: {len(e.failed)} of {e.jobs} jobs of a step failed; no tune result written",
                  file=sys.stderr)
            return 1
        wall = time.perf_counter() - t0
        workers = _workers(client)
    sys.stdout.write("".join(line + "\n" for line in lines))
    print(f"study tune: {jobs} jobs in {wall:.2f} s on {where} ({workers} at the end); cluster up in {up:.2f} s",
          file=sys.stderr)
    return 0


def _cluster_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler instead of a LocalCluster")
    p.add_argument("--retries", type=int, default=2, help="retries of a task that raises (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _model_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", type=Path, action="append", default=[], help="params file (repeatable)")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE")


def _map_parser(m: argparse.ArgumentParser) -> None:
    _model_args(m)
    m.add_argument("--controller")
    m.add_argument("--wob-regulation", choices=["auto", "on", "off"])
    m.add_argument("--observer", action="store_true")
    m.add_argument("--setpoints", type=grid, default=grid("3:15:13"))
    m.add_argument("--mu", type=grid)
    m.add_argument("--wob", type=grid)
    m.add_argument("--brake-force", type=grid)
    m.add_argument("--start", choices=["loaded", "rest"], default="loaded")
    m.add_argument("--transient", type=float, default=40.0)
    m.add_argument("--window", type=float, default=40.0)
    m.add_argument("--settle-horizon", type=float, default=60.0)
    m.add_argument("--out", type=Path, default=Path("bags/maps"))
    m.add_argument("--cells-per-task", type=int, metavar="N",
                   help="cells per Dask task (default: about eight tasks per worker)")
    _cluster_args(m)


def _sweep_parser(s: argparse.ArgumentParser) -> None:
    """drill_sim sweep's flags (see `drill_sim sweep --help`); unset ones keep the core's defaults."""
    _model_args(s)
    s.add_argument("--controller")
    s.add_argument("--rpm", type=grid)
    for flag in ("--brake-force", "--brake-at", "--ramp-time", "--duration", "--window-from", "--sample-rate", "--dt"):
        s.add_argument(flag, type=float)
    s.add_argument("--integrator", choices=["rk4", "dopri5", "rodas3", "rodas4"])
    s.add_argument("--out", type=Path, default=Path("bags/sweep"))
    _cluster_args(s)


def _tune_parser(t: argparse.ArgumentParser) -> None:
    """drill_sim tune's flags (see `drill_sim tune --help`); None leaves the default to the core."""
    _model_args(t)
    t.add_argument("--mu", type=comma_list)
    t.add_argument("--setpoints", type=comma_list)
    t.add_argument("--brake-forces", type=comma_list)
    t.add_argument("--ramp-time", type=float)
    t.add_argument("--hold-out", type=lambda s: s.split(","))
    t.add_argument("--brake-at", type=float)
    t.add_argument("--duration", type=float)
    t.add_argument("--kp", type=comma_list)
    t.add_argument("--ki", type=comma_list)
    t.add_argument("--derivative-filter", type=float)
    how = t.add_mutually_exclusive_group()
    how.add_argument("--no-verify", action="store_true")
    how.add_argument("--check-only", action="store_true")
    t.add_argument("--refine", type=int)
    t.add_argument("--passes", type=int)
    _cluster_args(t)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drill_experiments.study", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    _map_parser(sub.add_parser("map", help="drill_sim map's cells on Dask workers; the same CSV"))
    _sweep_parser(sub.add_parser("sweep", help="drill_sim sweep's runs on Dask workers; the same CSV"))
    _tune_parser(sub.add_parser("tune", help="drill_sim tune's simulations on Dask workers; the same lines"))
    a = ap.parse_args(argv)
    return {"map": map_cmd, "sweep": sweep_cmd, "tune": tune_cmd}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
