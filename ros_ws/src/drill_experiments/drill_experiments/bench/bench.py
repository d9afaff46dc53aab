#!/usr/bin/env python3
"""`make bench`: how fast the simulator is, as one Markdown table (bags/bench/bench.md, and
docs/results/bench.md when written to the default --out).

1. Simulation speed at equal accuracy: the open-loop stick-slip run of thesis Fig. 3.13 (field
   set, setpoint 6 rad/s, mu 0.4, load at 2 s, 100 s) by drill_sim and by scipy's solve_ivp on
   the same model (scipy_model.py, the same params file). Every candidate setting of each tool
   is measured against one tight reference on a 10 ms grid (max |omega_bit error|); for each
   error target the fastest drill_sim setting that meets it is compared with the fastest
   setting of each scipy method that meets it. drill_sim's time is the simulation alone (its
   `--timing` line: no process start, no file output); scipy's is the solve_ivp calls alone.
   Both are timed within one process, repeated (`drill_sim run --repeat`, solve_ivp called
   again), as a library's user would meet them; drill_sim's first run in a fresh process,
   which also pays for the kernel mapping its 1.5 MB of samples, is reported beside.
   drill_sim's candidates are rk4 at several steps, dopri5 and the stiff rodas4 at several
   tolerances. Also the simulated seconds per wall second of the default rk4, dopri5 and rodas4
   runs.
2. The whole programme: `drill_sim sweep` (Table 4.4: 6 speeds x 3 brake modes x 60 s on the
   lab rig) and `drill_sim scenario all` (Table 3.2), process wall time.
3. Map throughput in cells per second with --jobs 1 and 2, and the peak RSS of the map process.
4. The distributed string's whole run (Well B, and a 3,000 m string at 10 m cells) in simulated
   seconds per wall second, and its cost per cell-step; and against the same scheme at the same
   resolution in NumPy (numpy_distributed.py, the same params file), over the first 20 s.
5. Criterion estimates of the hot paths (drill_core/benches/hot_paths.rs).
6. The Fig. 3.13 run from Python through the bindings (`drill_core.simulate`) against the
   in-process time `drill_sim run --timing` gives for the same settings, timed in alternation.
7. A map of 200 cells on a Dask LocalCluster (`drill_experiments.study map`) of 1 and 2
   workers against `drill_sim map --jobs 1` and `--jobs 2`: cells per second once the cluster
   is up, its start-up apart.
8. The default Fig. 3.13 `drill_sim run` as a whole process, over its simulation's own time.

Every figure is measured in this run; ratios compare figures of this run. Times are the best
of a few repeats (a busy machine only ever slows a run down).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import re
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy

from .. import results
from ..repo import ROOT
from .scipy_model import Plant, load_plant_params, simulate_open_loop

DRILL_SIM = ROOT / "target" / "release" / "drill_sim"
FIELD = "params/field.yaml"
RIG = "params/lab_rig.yaml"

# The Fig. 3.13 run and the grid its error is measured on.
SETPOINT, MU, LOAD_AT, DURATION, GRID = 6.0, 0.4, 2.0, 100.0, 0.01
FIG_ARGS = ["--params", FIELD, "--controller", "open_loop", "--setpoint", str(SETPOINT),
            "--mu", str(MU), "--load-at", str(LOAD_AT), "--duration", str(DURATION)]
REF_TOL = 1e-13
TARGETS = [1e-3, 1e-5]
DRILL_RK4_DT = [0.005, 0.0025, 0.002, 0.001, 0.0005, 0.00025]


PER_DECADE = 4


def tolerance_grid(loosest: float, tightest: float) -> list[float]:
    """Tolerances from `loosest` to `tightest`, PER_DECADE to a decade. Every tool, ours and
    scipy's, is tried on this one grid, so that neither side's fastest setting that meets an
    error target is found more finely than the other's. Four to a decade: the max error at a
    given tolerance moves by tens of percent with the last bits of the arithmetic (a step
    more or less in 4000), so a coarser grid makes the pick near a target a matter of luck,
    and costs the tool that just misses a whole grid step."""
    lo = round(-PER_DECADE * np.log10(loosest))
    hi = round(-PER_DECADE * np.log10(tightest))
    return [float(f"{10 ** (-k / PER_DECADE):.3g}") for k in range(lo, hi + 1)]


DRILL_DOPRI_TOL = tolerance_grid(1e-4, 1e-12)
# The stiff integrator (sim.integrator rodas4), at the same tolerances as dopri5.
DRILL_STIFF = "rodas4"
DRILL_STIFF_TOL = DRILL_DOPRI_TOL
# The explicit methods' tightest is 1e-10: tighter, each run takes seconds and meets no target
# a looser one does not.
SCIPY = {"LSODA": tolerance_grid(1e-6, 1e-12), "RK45": tolerance_grid(1e-6, 1e-10),
         "DOP853": tolerance_grid(1e-6, 1e-10)}
MAP_GRID = ["--setpoints", "3:15:7", "--mu", "0.09,0.2,0.3,0.4"]


def sh(cmd: list[str]) -> str:
    return " ".join(shlex.quote(c) for c in cmd)


def machine() -> dict[str, str]:
    cpu = "unknown"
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
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    except OSError:
        rustc = "rustc not found"
    return {
        "cpu": cpu,
        "cores": f"{os.cpu_count()} logical ({len(os.sched_getaffinity(0))} usable)",
        "os": f"{osname}, Linux {platform.release()}",
        "tools": f"{rustc}; Python {platform.python_version()}, NumPy {np.__version__}, SciPy {scipy.__version__}",
    }


@dataclass
class Measured:
    label: str
    wall: float  # [s]
    error: float  # max |omega_bit - reference| on the grid [rad/s]
    evaluations: int
    # drill_sim: the first run in a fresh process [s] (its memory not yet mapped); None for scipy.
    first: float | None = None


def run_with_rusage(cmd: list[str]) -> tuple[str, float, int | None]:
    """Runs `cmd` from the repo root; returns its stdout, wall time [s] and peak RSS [KiB].

    The RSS comes from GNU time, which forks the command from its own small image: a process
    forked from this Python (hundreds of MiB with NumPy and SciPy) would report Python's
    resident set as its own peak, since Linux carries the peak across exec. None without it.
    """
    gnu_time = Path("/usr/bin/time")
    with tempfile.TemporaryDirectory() as tmp:
        rss_file = Path(tmp) / "rss"
        full = [str(gnu_time), "-f", "%M", "-o", str(rss_file), *cmd] if gnu_time.exists() else cmd
        started = time.perf_counter()
        r = subprocess.run(full, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - started
        if r.returncode != 0:
            raise RuntimeError(f"{sh(cmd)} failed ({r.returncode}):\n{r.stderr}")
        rss = int(rss_file.read_text().split()[-1]) if gnu_time.exists() else None
        return r.stdout, wall, rss


# drill_sim's in-process repeats (`--repeat`): from the fourth, glibc hands the run the memory
# the last one freed (the first comes by mmap, the next from a growing heap, both unmapped).
# Ten in each of three processes: the fastest of 21 warm runs is steady to a few percent on a
# noisy VM, where the best of five fresh processes moved by 20 % between runs.
IN_PROCESS = 10
DRILL_PROCESSES = 3
# SciPy's repeats of each solve_ivp call, unless one run takes longer than SCIPY_LONG [s].
SCIPY_REPEATS, SCIPY_LONG = 3, 2.0
# Alternating timings of each pair a ratio compares (simulation_speed).
DUEL_ROUNDS = 5


def drill_timing(cmd: list[str], processes: int) -> tuple[float, float, int]:
    """`cmd` (a `drill_sim run ... --timing`) in `processes` fresh processes of IN_PROCESS runs
    each: (fastest run, fastest first run of a process, evaluations)."""
    best, first, evals = float("inf"), float("inf"), 0
    for _ in range(processes):
        r = subprocess.run([*cmd, "--repeat", str(IN_PROCESS)], cwd=ROOT, capture_output=True,
                           text=True, check=True)
        line = next(ln for ln in r.stderr.splitlines() if ln.startswith("timing: "))
        fields = dict(kv.split("=") for kv in line.removeprefix("timing: ").split())
        best = min(best, float(fields["simulate_wall_s"]))
        first = min(first, float(fields["first_wall_s"]))
        evals = int(fields["rhs_evaluations"])
    return best, first, evals


def drill_cmd(extra: list[str], dt: float, csv: Path) -> list[str]:
    """The Fig. 3.13 run by drill_sim at control period `dt`, recorded on the grid to `csv`."""
    every = round(GRID / dt)
    assert abs(every * dt - GRID) < 1e-12, f"dt {dt} does not divide the grid"
    return [str(DRILL_SIM), "run", *FIG_ARGS, "--dt", str(dt), "--record-every", str(every),
            *extra, "--csv", str(csv), "--timing"]


def drill_run(extra: list[str], dt: float, tmp: Path) -> tuple[np.ndarray, float, float, int]:
    """One process of the Fig. 3.13 run by drill_sim: (omega_bit on the grid, fastest simulate
    wall, first run's wall, evals)."""
    csv = tmp / "run.csv"
    best, first, evals = drill_timing(drill_cmd(extra, dt, csv), 1)
    data = np.genfromtxt(csv, delimiter=",", names=True)
    grid = np.arange(len(data)) * GRID
    assert np.allclose(data["t"], grid), "drill_sim's samples are not on the grid"
    return data["omega_bit"], best, first, evals


def dopri_args(tol: float, integrator: str = "dopri5") -> list[str]:
    return ["--integrator", integrator, "-p", f"sim.rel_tol={tol:g}", "-p", f"sim.abs_tol={tol:g}"]


def simulation_speed(repeats: int, tmp: Path) -> tuple[list[list[str]], dict]:
    ref, _, _, _ = drill_run(dopri_args(REF_TOL), GRID, tmp)
    t_eval = np.round(np.arange(len(ref)) * GRID, 10)
    p = load_plant_params(ROOT / FIELD)
    plant = Plant(p)
    wob = float(p["bit_rock.weight_on_bit"])

    def scipy_run(method: str, tol: float) -> tuple[np.ndarray, float, int]:
        res = simulate_open_loop(plant, SETPOINT, DURATION, t_eval, mu=MU, wob=wob, load_at=LOAD_AT,
                                 method=method, rtol=tol, atol=tol)
        assert np.allclose(res.t, t_eval)
        return res.x[2], res.wall, res.nfev

    # The two references, independent solvers of the same model: their difference bounds the
    # error measurement itself.
    sc_ref, sc_ref_wall, _ = scipy_run("DOP853", 1e-12)
    ref_gap = float(np.max(np.abs(sc_ref - ref)))

    # Every candidate once (its error and a first timing), then the repeats in rounds over all
    # candidates: a slow spell of the machine (on this VM they last seconds) then falls on one
    # repeat of many candidates instead of on every repeat of a few.
    drill_cands = ([(f"rk4 dt {dt * 1e3:g} ms", ["--integrator", "rk4"], dt) for dt in DRILL_RK4_DT]
                   + [(f"dopri5 tol {tol:g}", dopri_args(tol), GRID) for tol in DRILL_DOPRI_TOL]
                   + [(f"{DRILL_STIFF} tol {tol:g}", dopri_args(tol, DRILL_STIFF), GRID)
                      for tol in DRILL_STIFF_TOL])
    drill: list[Measured] = []
    for label, extra, dt in drill_cands:
        w, wall, first, ev = drill_run(extra, dt, tmp)
        drill.append(Measured(label, wall, float(np.max(np.abs(w - ref))), ev, first))
    for _ in range(min(repeats, DRILL_PROCESSES) - 1):
        for m, (_, extra, dt) in zip(drill, drill_cands):
            wall, first, _ = drill_timing(drill_cmd(extra, dt, tmp / "run.csv"), 1)
            m.wall, m.first = min(m.wall, wall), min(m.first, first)
    scipys: dict[str, list[Measured]] = {}
    scipy_cands = [(method, tol) for method, tols in SCIPY.items() for tol in tols]
    for method, tol in scipy_cands:
        w, wall, ev = scipy_run(method, tol)
        scipys.setdefault(method, []).append(
            Measured(f"{method} tol {tol:g}", wall, float(np.max(np.abs(w - ref))), ev))
    scipy_ms = [m for ms in scipys.values() for m in ms]
    for _ in range(SCIPY_REPEATS - 1 if repeats > 1 else 0):
        for m, (method, tol) in zip(scipy_ms, scipy_cands):
            if m.wall <= SCIPY_LONG:  # longer: one run is a fair figure
                m.wall = min(m.wall, scipy_run(method, tol)[1])

    def fastest(ms: list[Measured], target: float) -> Measured | None:
        ok = [m for m in ms if m.error <= target]
        return min(ok, key=lambda m: m.wall) if ok else None

    def fmt(m: Measured) -> str:
        first = "" if m.first is None else f" (first run in a fresh process {m.first * 1e3:.1f} ms)"
        return f"{m.label}: {m.wall * 1e3:.1f} ms{first}, error {m.error:.1e}, {m.evaluations:.2e} evaluations"

    # The candidates each ratio may compare are then timed again in alternation, DUEL_ROUNDS
    # times, so that the two figures of a ratio come from the same minutes of the machine; each
    # keeps its fastest of all its runs. (The sweep above times all drill_sim candidates, then
    # all of SciPy's, minutes apart: on this VM a ratio moved from 133x to 105x between two
    # bench runs that way.) On each side these are the fastest candidate that meets the target
    # and every one meeting it with fewer evaluations, which a slow spell may have hidden (in
    # one run LSODA's tol 1e-10 measured 957 ms, in the one before 533 ms).
    def contenders(ms: list[Measured], target: float) -> list[Measured]:
        best = fastest(ms, target)
        if best is None:
            return []
        return [m for m in ms if m.error <= target and (m is best or m.evaluations < best.evaluations)]

    drill_of = {m.label: c for m, c in zip(drill, drill_cands)}
    scipy_of = {m.label: c for m, c in zip(scipy_ms, scipy_cands)}
    for target in TARGETS if repeats > 1 else []:
        ours = contenders(drill, target)
        theirs = [m for ms in scipys.values() for m in contenders(ms, target) if m.wall <= SCIPY_LONG]
        for _ in range(DUEL_ROUNDS if ours else 0):
            for d in ours:
                _, extra, dt = drill_of[d.label]
                wall, first, _ = drill_timing(drill_cmd(extra, dt, tmp / "run.csv"), 1)
                d.wall, d.first = min(d.wall, wall), min(d.first, first)
            for m in theirs:
                m.wall = min(m.wall, scipy_run(*scipy_of[m.label])[1])

    rows = []
    for target in TARGETS:
        d = fastest(drill, target)
        best_scipy = [(meth, fastest(ms, target)) for meth, ms in scipys.items()]
        reached = [(meth, m) for meth, m in best_scipy if m is not None]
        for meth, m in best_scipy:
            name = f"Fig. 3.13 run, max error <= {target:g} rad/s: drill_sim vs scipy {meth}"
            if d is None or m is None:
                who = "drill_sim" if d is None else f"scipy {meth}"
                rows.append([name, "n/a", ">= 100x", f"{who} reaches no candidate at this error"])
                continue
            best_mark = " (fastest scipy)" if m is min((x for _, x in reached), key=lambda x: x.wall) else ""
            rows.append([name, f"{m.wall / d.wall:.0f}x{best_mark}", ">= 100x",
                         f"drill_sim {fmt(d)}; scipy {fmt(m)}; against drill_sim's first run "
                         f"{m.wall / d.first:.0f}x"])
    defaults = []
    for label, extra in [("rk4, dt 1 ms", ["--integrator", "rk4"]),
                         ("dopri5, rtol 1e-8, atol 1e-10, dt 1 ms", ["--integrator", "dopri5"]),
                         (f"{DRILL_STIFF}, rtol 1e-8, atol 1e-10, dt 1 ms", ["--integrator", DRILL_STIFF])]:
        best, first, _ = drill_timing([str(DRILL_SIM), "run", *FIG_ARGS, *extra, "--timing"],
                                      min(repeats, DRILL_PROCESSES))
        defaults.append([f"Fig. 3.13 run, drill_sim {label} (recording every period)",
                         f"{DURATION / best:,.0f} simulated s per wall s", "-",
                         f"{DURATION:g} s in {best * 1e3:.1f} ms, one core (first run in a fresh "
                         f"process {first * 1e3:.1f} ms)"])
    rows += defaults
    rows.append(["Reference check: drill_sim dopri5 tol 1e-13 vs scipy DOP853 tol 1e-12",
                 f"{ref_gap:.1e} rad/s", "<< smallest target",
                 f"max |omega_bit difference| over {len(ref)} grid points; scipy took {sc_ref_wall:.1f} s"])
    detail = {"drill_sim": [m.__dict__ for m in drill], "scipy": {k: [m.__dict__ for m in v] for k, v in scipys.items()},
              "reference_gap": ref_gap}
    return rows, detail


def programme(repeats: int) -> tuple[list[list[str]], list[str]]:
    out = ROOT / "bags" / "bench"
    sweep = [str(DRILL_SIM), "sweep", "--params", RIG, "--out", str(out / "sweep")]
    scen = [str(DRILL_SIM), "scenario", "all", "--params", FIELD, "--no-png", "--out", str(out / "scenarios")]
    sweeps, scens, inner = [], [], []
    for _ in range(repeats):
        text, wall, _ = run_with_rusage(sweep)
        sweeps.append(wall)
        inner.append(float(text.split(" s wall")[0].split(" in ")[-1]))
        scens.append(run_with_rusage(scen)[1])
    total = [a + b for a, b in zip(sweeps, scens)]
    best = min(range(repeats), key=lambda i: total[i])
    rows = [["Whole programme: sweep (18 cases x 60 s, lab rig) + scenario all (5, field)",
             f"{total[best]:.2f} s", "well under 1 s",
             f"sweep {sweeps[best]:.2f} s (its cases {inner[best]:.2f} s, on all cores), scenario all "
             f"{scens[best]:.2f} s (one core, writes 5 full-rate CSVs); process wall, best of {repeats}, "
             f"median total {statistics.median(total):.2f} s"]]
    return rows, [sh(sweep), sh(scen)]


def maps() -> tuple[list[list[str]], list[str]]:
    out = ROOT / "bags" / "bench" / "maps"
    rates, rss, cmds = {}, {}, []
    for jobs in (1, 2):
        cmd = [str(DRILL_SIM), "map", "--params", FIELD, *MAP_GRID, "--no-png", "--jobs", str(jobs), "--out", str(out)]
        text, _, rss[jobs] = run_with_rusage(cmd)
        head = text.splitlines()[0]  # "map ...: N cells in X s wall on J thread(s); ..."
        cells = int(head.split(": ", 1)[1].split(" cells")[0])
        wall = float(head.split(" cells in ")[1].split(" s wall")[0])
        rates[jobs] = (cells / wall, cells, wall)
        cmds.append(sh(cmd))
    r1, r2 = rates[1], rates[2]
    rows = [
        ["Map throughput, --jobs 1", f"{r1[0]:.1f} cells/s", "-", f"{r1[1]} cells (field, gain_scheduled, 7 setpoints x 4 mu) in {r1[2]:.2f} s"],
        ["Map throughput, --jobs 2", f"{r2[0]:.1f} cells/s", "-", f"{r2[1]} cells in {r2[2]:.2f} s"],
        ["Map scaling, 2 threads over 1", f"{r2[0] / r1[0]:.2f}x", "2x on 2 cores", "same grid, same run"],
        ["Peak RSS of drill_sim map",
         "n/a (no /usr/bin/time)" if rss[2] is None else f"{rss[2] / 1024:.0f} MiB (--jobs 2), {rss[1] / 1024:.0f} MiB (--jobs 1)",
         "-", "maximum resident set size of the process (GNU time %M)"],
    ]
    return rows, cmds


WELL_B = "params/aarsnes_shor_well_b.yaml"
WELL_B_SETPOINT = "4.18879"  # MAIN.m's 40 rpm [rad/s]
WELL_B_ARGS = ["--setpoint", WELL_B_SETPOINT, "--duration", "60"]
# A 3,000 m string at 10 m cells: Well B's sections with the pipe lengthened, 300 cells.
LONG_STRING = ["-p", "distributed.section_length=[2770.0,230.0]", "-p", "distributed.cells=300"]


# The NumPy model of the same scheme (numpy_distributed.py; tests/test_numpy_distributed.py holds
# it to drill_sim sample for sample) over the first NUMPY_DURATION s of each case, and drill_sim
# over the same seconds, because Well B's whole 60 s take the NumPy model seconds a run. Each tool's
# simulated seconds per wall second over these 20 s are within about 5 % of its rate over the
# whole run (NumPy's sub-step does the same array operations whatever the string does).
NUMPY_DURATION, NUMPY_ROUNDS, NUMPY_REPEATS = 20.0, 3, 2


def timing_fields(cmd: list[str]) -> dict[str, str]:
    """The `timing:` line `cmd` prints on standard error, as key=value pairs."""
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    line = next(ln for ln in r.stderr.splitlines() if ln.startswith("timing: "))
    return dict(kv.split("=") for kv in line.removeprefix("timing: ").split())


def distributed(repeats: int) -> tuple[list[list[str]], list[str]]:
    """The distributed string's whole run (control loop, sub-steps, recording at the 10 ms step)
    in simulated seconds per wall second, and its cost per cell-step; then drill_sim over the
    NumPy model of the same scheme at the same resolution, the two timed in alternation
    NUMPY_ROUNDS times so that both figures come from the same minutes of the machine."""
    rows, cmds = [], []
    short = ["--setpoint", WELL_B_SETPOINT, "--duration", f"{NUMPY_DURATION:g}"]
    for label, extra, goal in (("Well B, 2,500 m at 1,000 cells", [], ">= 100x"),
                               ("3,000 m at 10 m cells (300)", LONG_STRING, ">= 2,000x")):
        cmd = [str(DRILL_SIM), "run", "--params", WELL_B, *WELL_B_ARGS, *extra, "--timing",
               "--repeat", str(repeats)]
        f = timing_fields(cmd)
        best, first = float(f["simulate_wall_s"]), float(f["first_wall_s"])
        sim, steps = float(f["simulated_s"]), int(f["cell_steps"])
        rows.append([f"Distributed string, {label}: simulated s per wall s", f"{sim / best:,.0f}x", goal,
                     f"{best * 1e9 / steps:.1f} ns per cell-step ({steps:.3g} cell-steps in {best:.3f} s, best of "
                     f"{repeats} in one process; the first {first:.3f} s, {sim / first:,.0f}x); one core"])
        cmds.append(sh(cmd))
        ours = [str(DRILL_SIM), "run", "--params", WELL_B, *short, *extra, "--timing", "--repeat", str(repeats)]
        theirs = [sys.executable, "-m", "drill_experiments.bench.numpy_distributed", "--params", WELL_B, *short,
                  *extra, "--timing", "--repeat", str(NUMPY_REPEATS)]
        d_best = n_best = float("inf")
        for _ in range(NUMPY_ROUNDS):
            n = timing_fields(theirs)
            d = timing_fields(ours)
            n_best, d_best = min(n_best, float(n["simulate_wall_s"])), min(d_best, float(d["simulate_wall_s"]))
        assert n["cell_steps"] == d["cell_steps"], "the NumPy model is not at drill_sim's resolution"
        short_steps = int(d["cell_steps"])
        rows.append([f"Distributed string, {label}: drill_sim over NumPy, same scheme and resolution",
                     f"{n_best / d_best:.1f}x", ">= 50x",
                     f"simulated s per wall s over the first {NUMPY_DURATION:g} s: drill_sim "
                     f"{NUMPY_DURATION / d_best:,.0f}, NumPy {NUMPY_DURATION / n_best:,.1f} "
                     f"(drill_experiments.bench.numpy_distributed, the same samples to rounding), "
                     f"{d_best * 1e9 / short_steps:.1f} against {n_best * 1e9 / short_steps:.0f} ns per cell-step; "
                     f"fastest of {NUMPY_ROUNDS} alternated processes of {repeats} and {NUMPY_REPEATS} runs; "
                     f"drill_sim over the whole {sim:g} s: {sim / best:,.0f} (row above); one core"])
        cmds += [sh(theirs), sh(ours)]
    return rows, cmds


BIG_BAG_MB = 2000
DRILL_BAG = DRILL_SIM.parent / "drill_bag"
BAG_SYNTH = DRILL_SIM.parent / "examples" / "drill_bag_synth"
BAG_STREAM = DRILL_SIM.parent / "examples" / "drill_bag_stream"
# What `play` replays of the big bag: this much log time from its middle, this many times faster.
PLAY_WINDOW_S, PLAY_RATE = 20.0, 20.0


def drop_page_cache() -> bool:
    """Empties the kernel's page cache (root only), so a reader is timed on a cold file."""
    try:
        os.sync()
        Path("/proc/sys/vm/drop_caches").write_text("3\n")
        return True
    except OSError:
        return False


def big_bag() -> tuple[list[list[str]], list[str]]:
    """`drill_bag info`, the streaming reader and `drill_bag play` on a bag of BIG_BAG_MB
    megabytes, written by drill_bag's own writer (examples/drill_bag_synth: 1 kHz joint states
    and torsion, a 4096-bin spectrum a second)."""
    missing = [str(p) for p in (BAG_SYNTH, BAG_STREAM) if not p.exists()]
    if missing:
        return [["drill_bag info, 2 GB bag", "n/a", "< 1 s", f"{', '.join(missing)} not built"]], []
    out = ROOT / "bags" / "bench" / "big_bag"
    shutil.rmtree(out, ignore_errors=True)
    started = time.perf_counter()
    subprocess.run([str(BAG_SYNTH), str(out), str(BIG_BAG_MB)], cwd=ROOT, check=True, capture_output=True)
    written = time.perf_counter() - started
    size = sum(f.stat().st_size for f in out.glob("*.mcap"))
    cold = drop_page_cache()
    cmd = [str(DRILL_BAG), "info", str(out)]
    text, wall, rss = run_with_rusage(cmd)
    mib = lambda kib: "n/a" if kib is None else f"{kib / 1024:.1f} MiB"  # noqa: E731
    rows = [[f"drill_bag info on a {size / 1e9:.2f} GB bag", f"{wall:.2f} s, peak RSS {mib(rss)}", "< 1 s",
             f"{'cold page cache' if cold else 'warm page cache (not root: could not drop it)'}; "
             f"the file is mapped and only its summary section read; written in {written:.0f} s"]]
    cmds = [sh(cmd)]
    duration = float(re.search(r"Duration:\s+([0-9.]+)s", text)[1])
    stream_cmd = [str(BAG_STREAM), str(out)]
    counted, s_wall, s_rss = run_with_rusage(stream_cmd)
    got = dict(kv.split("=") for kv in counted.split())
    rows.append([f"Streaming reader of play over the whole {size / 1e9:.2f} GB bag", f"peak RSS {mib(s_rss)}",
                 "<= 150 MB", f"{int(got['messages']):,} messages ({int(got['bytes']) / 1e9:.2f} GB of CDR, "
                 f"{duration / 3600:.1f} h of log time) in log-time order in {s_wall:.1f} s, at most "
                 f"{int(got['peak_buffered']):,} held at once (examples/drill_bag_stream: drill_bag::messages, "
                 "no DDS)"])
    cmds.append(sh(stream_cmd))
    play_cmd = ["scripts/loopback.sh", str(DRILL_BAG), "play", str(out), "--start-offset", f"{duration / 2:.0f}",
                "--playback-duration", f"{PLAY_WINDOW_S:g}", "--rate", f"{PLAY_RATE:g}"]
    _, p_wall, p_rss = run_with_rusage(play_cmd)
    rows.append([f"drill_bag play from the middle of the {size / 1e9:.2f} GB bag", f"peak RSS {mib(p_rss)}",
                 "<= 150 MB", f"{PLAY_WINDOW_S:g} s of log time at {PLAY_RATE:g}x in {p_wall:.1f} s, DDS on loopback; "
                 "the chunks before the offset are skipped by their index, unread"])
    cmds.append(sh(play_cmd))
    shutil.rmtree(out, ignore_errors=True)
    return rows, cmds


def python_bindings() -> tuple[list[list[str]], list[str]]:
    """The Fig. 3.13 run from Python against drill_sim's own timing of it. The two are timed in
    alternation, DUEL_ROUNDS times, so that both figures come from the same minutes of the
    machine; each keeps its fastest. The Python figure is the whole call (the params file loaded
    and checked, the run, the Run object), which drill_sim's `--timing` leaves out."""
    import drill_core

    cmd = [str(DRILL_SIM), "run", *FIG_ARGS, "--timing"]
    py_best = cli_best = float("inf")
    for _ in range(DUEL_ROUNDS):
        cli_best = min(cli_best, drill_timing(cmd, 1)[0])
        for _ in range(IN_PROCESS):
            started = time.perf_counter()
            drill_core.simulate(str(ROOT / FIELD), controller="open_loop", setpoint=SETPOINT, mu=MU,
                                load_at=LOAD_AT, duration=DURATION)
            py_best = min(py_best, time.perf_counter() - started)
    rows = [["Fig. 3.13 run from Python (drill_core.simulate), rk4 dt 1 ms", f"{py_best / cli_best:.2f}x",
             "<= 1.2x", f"{py_best * 1e3:.1f} ms per call (params file loaded, run, columns as views of its "
             f"buffer) against drill_sim run --timing {cli_best * 1e3:.1f} ms (the simulation alone); fastest "
             f"of {DUEL_ROUNDS} x {IN_PROCESS} each, alternated; the same samples (tests/test_bindings.py)"]]
    return rows, [sh(cmd)]


def whole_process(processes: int = 10) -> tuple[list[list[str]], list[str]]:
    """The default Fig. 3.13 `drill_sim run` as a process: its wall time from fork to exit, over
    the simulation's own wall time that its `--timing` line gives, both from the same process;
    the fastest process of `processes` is kept. The line's summary time and the remainder
    (start-up, the params file, exit) say where the rest goes."""
    cmd = [str(DRILL_SIM), "run", *FIG_ARGS, "--timing"]
    best = None
    for _ in range(processes):
        started = time.perf_counter()
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - started
        line = next(ln for ln in r.stderr.splitlines() if ln.startswith("timing: "))
        f = dict(kv.split("=") for kv in line.removeprefix("timing: ").split())
        sim, summary = float(f["simulate_wall_s"]), float(f["summary_wall_s"])
        if best is None or wall < best[0]:
            best = (wall, sim, summary)
    wall, sim, summary = best
    rest = wall - sim - summary
    rows = [["Fig. 3.13 drill_sim run as a whole process over its simulation (rk4, dt 1 ms, 100 s)",
             f"{wall / sim:.2f}x", "<= 1.2x",
             f"process {wall * 1e3:.1f} ms from fork to exit = simulation {sim * 1e3:.1f} ms + summary "
             f"{summary * 1e3:.1f} ms + the rest {rest * 1e3:.1f} ms (start-up, params file, output, exit); "
             f"fastest of {processes} processes, each figure from that process. What limits it: the summary's "
             f"two Hann spectra of the 88,001-sample metrics window (12-100 s inclusive), a prime length, "
             f"which rustfft transforms by Rader's algorithm and plans once per process"]]
    return rows, [sh(cmd)]


# 25 setpoints x 4 mu x 2 WOB = 200 cells.
STUDY_GRID = ["--setpoints", "3:15:25", "--mu", "0.09,0.2,0.3,0.4", "--wob", "60000,97347"]


def dask_map(rounds: int = 3) -> tuple[list[list[str]], list[str]]:
    """The same 200-cell map by drill_sim map and by the Dask study, each with 1 and 2 workers,
    from the lines each prints; the two CSVs must be the same file. The two commands alternate,
    `rounds` times each, and each keeps its fastest: the machine's drift over a minute moves a
    single map's time by a third here, more than the difference being measured."""
    out = ROOT / "bags" / "bench" / "study"
    rows, cmds, rate = [], [], {}
    for n in (1, 2):
        cli = [str(DRILL_SIM), "map", "--params", FIELD, *STUDY_GRID, "--no-png", "--jobs", str(n),
               "--out", str(out / "cli")]
        study = [sys.executable, "-m", "drill_experiments.study", "map", "--params", FIELD, *STUDY_GRID,
                 "--workers", str(n), "--no-progress", "--out", str(out / "dask")]
        walls: dict[str, list[float]] = {"cli": [], "dask": []}
        ups, tasks = [], ""
        for _ in range(rounds):
            head = subprocess.run(cli, cwd=ROOT, capture_output=True, text=True, check=True).stdout.splitlines()[0]
            cells = int(head.split(": ", 1)[1].split(" cells")[0])
            walls["cli"].append(float(head.split(" cells in ")[1].split(" s wall")[0]))
            line = subprocess.run(study, cwd=ROOT, capture_output=True, text=True, check=True).stdout.splitlines()[-1]
            walls["dask"].append(float(line.split(" cells in ")[1].split(" s on ")[0]))
            ups.append(float(line.split("cluster up in ")[1].split(" s")[0]))
            tasks = line.split(" cells/s, ")[1].split(" tasks")[0]
        for k in walls:
            rate[k, n] = cells / min(walls[k])
        same = all((out / "cli" / f.name).read_bytes() == f.read_bytes() for f in (out / "dask").glob("*.csv"))
        spread = ", ".join(f"{k} {min(w):.2f}-{max(w):.2f} s" for k, w in walls.items())
        rows.append([f"Map of {cells} cells on a Dask LocalCluster of {n} worker(s) vs drill_sim map --jobs {n}",
                     f"{rate['dask', n] / rate['cli', n]:.2f}x", ">= 0.8x (within 20 %)",
                     f"{rate['dask', n]:.1f} cells/s once the cluster is up ({tasks} tasks; start-up "
                     f"{min(ups):.2f}-{max(ups):.2f} s) against {rate['cli', n]:.1f} cells/s; fastest of {rounds}, "
                     f"alternated ({spread}); the same CSV: {'yes' if same else 'NO'}"])
        cmds += [sh(cli), sh(study)]
    rows.append(["Map scaling on Dask, 2 workers over 1", f"{rate['dask', 2] / rate['dask', 1]:.2f}x", "2x on 2 cores",
                 f"drill_sim map: {rate['cli', 2] / rate['cli', 1]:.2f}x"])
    return rows, cmds


def criterion() -> tuple[list[list[str]], list[str]]:
    cargo = shlex.split(os.environ.get("BENCH_CARGO", "cargo"))
    cmd = [*cargo, "bench", "--quiet", "-p", "drill_core", "--bench", "hot_paths"]
    started = time.time()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    rows = []
    for bench in sorted((target / "criterion").glob("*/*/new/benchmark.json")):
        if bench.stat().st_mtime < started:
            continue  # a benchmark this run did not measure (renamed or removed)
        meta = json.loads(bench.read_text())
        est = json.loads((bench.parent / "estimates.json").read_text())
        # The median: a busy machine adds slow outliers, which move the mean more.
        median = est["median"]["point_estimate"]
        lo, hi = (est["median"]["confidence_interval"][k] for k in ("lower_bound", "upper_bound"))
        unit, scale = next((u, s) for u, s in (("s", 1e9), ("ms", 1e6), ("µs", 1e3), ("ns", 1.0)) if median >= s)
        rows.append([f"Criterion: {meta['full_id']}", f"{median / scale:.3g} {unit}", "-",
                     f"median per call, 95 % CI {lo / scale:.3g}..{hi / scale:.3g} {unit} (benches/hot_paths.rs)"])
    return rows, [sh(cmd)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="repeats of each drill_sim timing (best is kept)")
    ap.add_argument("--no-criterion", action="store_true", help="skip cargo bench")
    default_out = ROOT / "bags" / "bench" / "bench.md"
    ap.add_argument("--out", type=Path, default=default_out,
                    help="the table (default: also docs/results/bench.md, which the docs link to)")
    a = ap.parse_args()
    if not DRILL_SIM.exists():
        print(f"bench: {DRILL_SIM} is missing; run `make setup` first", file=sys.stderr)
        return 2
    started = time.perf_counter()
    load_before = Path("/proc/loadavg").read_text().split()[0]
    m = machine()
    with tempfile.TemporaryDirectory() as tmp:
        print("bench: simulation speed against scipy (about a minute) ...", file=sys.stderr)
        rows, detail = simulation_speed(a.repeats, Path(tmp))
    print("bench: sweep and scenarios ...", file=sys.stderr)
    prog_rows, prog_cmds = programme(min(a.repeats, 3))
    print("bench: maps ...", file=sys.stderr)
    map_rows, map_cmds = maps()
    print("bench: the distributed string ...", file=sys.stderr)
    dist_rows, dist_cmds = distributed(a.repeats)
    print("bench: drill_bag info on a 2 GB bag ...", file=sys.stderr)
    bag_rows, bag_cmds = big_bag()
    print("bench: the Python bindings and drill_sim run's whole process ...", file=sys.stderr)
    py_rows, py_cmds = python_bindings()
    proc_rows, proc_cmds = whole_process()
    print("bench: a map on Dask ...", file=sys.stderr)
    dask_rows, dask_cmds = dask_map()
    crit_rows, crit_cmds = ([], [])
    if not a.no_criterion:
        print("bench: criterion (cargo bench) ...", file=sys.stderr)
        crit_rows, crit_cmds = criterion()
    rows += prog_rows + map_rows + dist_rows + bag_rows + proc_rows + py_rows + dask_rows + crit_rows
    rel = lambda s: s.replace(str(ROOT) + "/", "")  # noqa: E731
    lines = [
        "# drill_sim benchmarks",
        "",
        f"Machine: {m['cpu']}, {m['cores']}; {m['os']}.  ",
        f"Tools: {m['tools']}.  ",
        f"Command: `make bench` (`{rel(sh([sys.executable, *sys.argv]))}`), {time.strftime('%Y-%m-%d %H:%M')}, "
        f"{time.perf_counter() - started:.0f} s; 1-min load average {load_before} before, "
        f"{Path('/proc/loadavg').read_text().split()[0]} after (other work on the machine slows the figures).  ",
        f"Simulation-speed case: `drill_sim run {' '.join(FIG_ARGS)}` against `drill_experiments.bench.scipy_model`; "
        f"error = max |omega_bit - reference| on a {GRID * 1e3:g} ms grid, reference drill_sim dopri5 "
        f"rel/abs tol {REF_TOL:g}.  ",
        "Programme, maps, distributed string: "
        + "; ".join(f"`{rel(c)}`" for c in prog_cmds + map_cmds + dist_cmds + bag_cmds) + ".  ",
        f"Whole process: `{rel(proc_cmds[0])}`, timed from fork to exit.  ",
        f"Python bindings: `drill_core.simulate` of the simulation-speed case against `{rel(py_cmds[0])}`.  ",
        "Dask: " + "; ".join(f"`{rel(c)}`" for c in dask_cmds) + ".  ",
        *(["Criterion: " + "; ".join(f"`{c}`" for c in crit_cmds) + "."] if crit_cmds else []),
        "",
        "| measurement | result | goal | how |",
        "|---|---|---|---|",
        *("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows),
        "",
    ]
    text = "\n".join(lines)
    print(text)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text)
    (a.out.with_suffix(".json")).write_text(json.dumps(detail, indent=1))
    print(f"bench: written {rel(str(a.out))} and {rel(str(a.out.with_suffix('.json')))}", file=sys.stderr)
    # Only a whole run replaces the published table.
    published = (results.publish("bench.md", "bench", __spec__.name, text, a.out, default_out)
                 if not a.no_criterion else None)
    if published:
        print(f"bench: written {rel(str(published))}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
