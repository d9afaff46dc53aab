"""Studies spread over a Dask cluster: `python -m drill_experiments.study map ...` computes the
cells of `drill_sim map` on Dask workers and writes the very CSV `drill_sim map --no-png` writes.

A LocalCluster of --workers processes by default (one thread each: a cell is one core's work),
or the scheduler at --scheduler for a real cluster. Each setpoint's unloaded start-up settles
once, as in drill_sim map, and its cells depend on it. A cell that raises is retried
(--retries), and a cell whose worker dies is rescheduled by Dask on another worker; a cell that
still fails is reported with its inputs and the map is not written (exit status 1), so no
cell is ever dropped silently. Every cell is the core's own evaluation (drill_core.map_cell),
so the rows do not depend on how many workers computed them.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import drill_core

# For tests: the first cell to start on a worker ends that worker's process (once per marker
# file), as a machine lost mid-map would; and every cell at one setpoint raises, as a cell
# that fails on every try would.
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


def overrides(pairs: list[str]) -> dict[str, str]:
    out = {}
    for kv in pairs:
        name, sep, value = kv.partition("=")
        if not sep:
            raise SystemExit(f"study: -p '{kv}': expected NAME=VALUE")
        out[name.strip()] = value
    return out


def _settle(common: dict, setpoint: float) -> tuple[bool, float]:
    c = dict(common)
    for key in ("start", "transient", "window"):
        c.pop(key)
    params_file = c.pop("params_file")
    return drill_core.map_settle(params_file, setpoint=setpoint, **c)


def _cell(common: dict, cell: tuple, settle: tuple[bool, float]) -> str:
    marker = os.environ.get(CRASH_ONCE)
    if marker:
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.close(fd)
            os._exit(17)
    _, sp, mu, wob, brake = cell
    if os.environ.get(FAIL_AT) and float(os.environ[FAIL_AT]) == sp:
        raise RuntimeError(f"{FAIL_AT}={sp}: this cell fails on purpose")
    c = dict(common)
    params_file = c.pop("params_file")
    return drill_core.map_cell(params_file, setpoint=sp, mu=mu, wob=wob, brake_force=brake, settle=settle, **c)["row"]


def map_cmd(a: argparse.Namespace) -> int:
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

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
    cells = plan["cells"]
    started = time.perf_counter()
    if a.scheduler:
        client = Client(a.scheduler)
        where = f"the scheduler at {a.scheduler}"
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
        where = f"a LocalCluster of {a.workers} worker(s)"
    up = time.perf_counter() - started
    try:
        t0 = time.perf_counter()
        settles = {i: client.submit(_settle, common, sp, retries=a.retries, pure=False)
                   for i, sp in enumerate(a.setpoints)}
        futures = [client.submit(_cell, common, c, settles[c[0]], retries=a.retries, pure=False) for c in cells]
        index = {f.key: k for k, f in enumerate(futures)}
        rows: list[str | None] = [None] * len(cells)
        failed = []
        bar = tqdm(total=len(cells), unit="cell", disable=a.no_progress, file=sys.stderr)
        for f in as_completed(futures):
            k = index[f.key]
            if f.status == "finished":
                rows[k] = f.result()
            else:
                failed.append((cells[k], f.exception()))
            bar.update()
        bar.close()
        wall = time.perf_counter() - t0
        workers = len(client.scheduler_info()["workers"])
    finally:
        client.close()
        if not a.scheduler:
            cluster.close()
    if failed:
        for (_, sp, mu, wob, brake), err in failed:
            print(f"study: cell setpoint {sp} rad/s, mu {mu}, wob {wob} N, brake {brake} N failed after "
                  f"{a.retries} retries: {err!r}", file=sys.stderr)
        print(f"study: {len(failed)} of {len(cells)} cells failed; no map written", file=sys.stderr)
        return 1
    stem = "+".join(Path(p).stem for p in a.params) or "defaults"
    name = f"map_{stem}_{plan['controller']}{'_rest' if a.start == 'rest' else ''}.csv"
    a.out.mkdir(parents=True, exist_ok=True)
    text = "".join(f"# {c}\n" for c in plan["comments"]) + ",".join(drill_core.MAP_COLUMNS) + "\n"
    text += "".join(r + "\n" for r in rows)
    (a.out / name).write_text(text)
    print(f"study map {name}: {len(cells)} cells in {wall:.2f} s on {where} ({workers} at the end), "
          f"{len(cells) / wall:.1f} cells/s; cluster up in {up:.2f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drill_experiments.study", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("map", help="drill_sim map's cells on Dask workers; the same CSV")
    m.add_argument("--params", type=Path, action="append", default=[], help="params file (repeatable)")
    m.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE")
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
    m.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    m.add_argument("--scheduler", help="address of a running Dask scheduler instead of a LocalCluster")
    m.add_argument("--retries", type=int, default=2, help="retries of a cell that raises (default 2)")
    m.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    return map_cmd(a)


if __name__ == "__main__":
    sys.exit(main())
