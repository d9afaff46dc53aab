"""Stick-slip maps of the distributed string as a user runs them (`drill_sim map` on a well's
params file), and the published benchmark (docs/results/wells.md), which must be what
`make wells` computes."""

from __future__ import annotations

import csv
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from drill_experiments.batch import wells_table

WELL_B = ROOT / "params" / "aarsnes_shor_well_b.yaml"
WELLS_RESULTS = ROOT / "docs" / "results" / "wells.md"


def drill_sim(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["drill_sim", *args], cwd=cwd, capture_output=True, text=True, timeout=600)


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def make_var(name: str) -> str:
    m = re.search(rf"^{name} := (.*)$", (ROOT / "Makefile").read_text(), re.M)
    assert m, f"Makefile has no {name}"
    return m.group(1).strip()


def test_a_well_map_over_depth_and_over_wob(tmp_path: Path):
    out = tmp_path / "wells"
    r = drill_sim("map", "--params", str(WELL_B), "--controller", "soft_torque", "--setpoints", "4,16",
                  "--depths", "1500,2500", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    depth = rows(out / "well_map_aarsnes_shor_well_b_soft_torque_depth.csv")
    assert [(float(c["depth"]), float(c["setpoint"])) for c in depth] == [
        (1500, 4), (1500, 16), (2500, 4), (2500, 16)]
    # The cell length of the file (2.5 m) at every depth, and no weight on bit off bottom.
    assert [int(c["cells"]) for c in depth] == [600, 600, 1000, 1000]
    assert all(float(c["wob"]) == 0 for c in depth)
    png = out / "well_map_aarsnes_shor_well_b_soft_torque_depth.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    # The source's well sticks and slips at 4 rad/s at its own depth (MAIN.m's case at ~38 rpm).
    at_2500_slow = depth[2]
    assert at_2500_slow["stick_slip"] == "true" and float(at_2500_slow["stick_fraction"]) > 0.1
    free = sum(c["stick_slip"] == "false" for c in depth)
    assert f"free of stick-slip {free}/4" in r.stdout
    m = wells_table.read_map(out / "well_map_aarsnes_shor_well_b_soft_torque_depth.csv")
    assert m.free == free
    # The summary line's envelope and the table's agree on the same file.
    for d, sp in m.envelope():
        shown = "none" if sp is None else f"{sp:g} rad/s"
        assert f"{d:g} m: {shown}" in r.stdout, (d, sp, r.stdout)

    r = drill_sim("map", "--params", str(WELL_B), "--controller", "soft_torque", "--setpoints", "16",
                  "--wob", "0,80000", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    wob = rows(out / "well_map_aarsnes_shor_well_b_soft_torque_wob.csv")
    assert [float(c["wob"]) for c in wob] == [0, 80000]
    assert all(float(c["depth"]) == 2500 for c in wob)
    # The bit law's torque loads the string: more surface torque with weight on the bit (the
    # thesis's law falls with speed, so at 16 rad/s it adds a few hundred N m).
    assert float(wob[1]["max_string_torque"]) > float(wob[0]["max_string_torque"])


def test_a_well_map_refuses_the_two_dof_options_with_the_flag_named(tmp_path: Path):
    for args, flag in [(["--mu", "0.3"], "--mu"), (["--brake-force", "1"], "--brake-force"),
                       (["--start", "rest"], "--start"), (["--settle-horizon", "30"], "--settle-horizon"),
                       (["--depths", "100"], "--depths")]:
        r = drill_sim("map", "--params", str(WELL_B), "--setpoints", "4", *args, "--out", str(tmp_path),
                      cwd=tmp_path)
        assert r.returncode == 2, (args, r.stderr)
        assert flag in r.stderr, r.stderr
    r = drill_sim("map", "--params", str(ROOT / "params" / "field.yaml"), "--depths", "1000",
                  "--out", str(tmp_path), cwd=tmp_path)
    assert r.returncode == 2 and "distributed" in r.stderr, r.stderr
    assert not list(tmp_path.glob("*map_*")), "a refused map must write nothing"


def test_wells_table_names_the_line_of_a_malformed_row(tmp_path: Path):
    p = tmp_path / "well_map_w_stiff_pi_depth.csv"
    p.write_text("# c\nsetpoint,depth,wob,severity,stick_slip\n4,1000,0,0.1,false\n4,2000,0,oops,true\n")
    with pytest.raises(ValueError, match=r"well_map_w_stiff_pi_depth.csv:4"):
        wells_table.read_map(p)
    r = subprocess.run([sys.executable, "-m", "drill_experiments.batch.wells_table", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and ":4:" in r.stderr


def test_the_published_benchmark_is_what_make_wells_computes(tmp_path: Path):
    """Reruns one map of `make wells` with its grid and holds the published rows to it; the runs
    are deterministic, so any difference means the table is stale."""
    published = WELLS_RESULTS.read_text()
    for well in make_var("WELLS").split():
        for c in make_var("WELL_CONTROLLERS").split():
            assert re.search(rf"^\| `{c}` \|", published, re.M), c
        assert f"`{well}` off bottom" in published and f"`{well}` on bottom" in published
    args = [*make_var("WELL_SPEEDS").split(), *make_var("WELL_DEPTHS").split()]
    r = drill_sim("map", "--params", str(WELL_B), "--controller", "stiff_pi", *args, "--no-png",
                  "--out", str(tmp_path), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = wells_table.read_map(tmp_path / "well_map_aarsnes_shor_well_b_stiff_pi_depth.csv")
    summary_row = re.search(r"^\| `stiff_pi` \| .*$", published, re.M).group(0)
    columns = [h.strip() for h in published.splitlines()[published.splitlines().index(
        next(l for l in published.splitlines() if l.startswith("| controller | `")))].split("|")[2:-1]]
    cells = [x.strip() for x in summary_row.split("|")[2:-1]]
    assert cells[columns.index("`aarsnes_shor_well_b` off bottom")] == m.summary(), \
        "docs/results/wells.md differs from `make wells`; run `make wells` to rewrite it"
    section = published.split("`aarsnes_shor_well_b` off bottom:")[1]
    env_row = re.search(r"^\| `stiff_pi` \| .*$", section, re.M).group(0)
    assert [x.strip() for x in env_row.split("|")[2:-1]] == [wells_table.rpm_label(sp) for _, sp in m.envelope()]
    grid = published.split("`stiff_pi` on `aarsnes_shor_well_b`, off bottom:")[1].strip().splitlines()
    assert grid[: len(m.grid())] == m.grid(), "the published map differs from a rerun of it"


# `make` runs `make setup`, which two pytest-xdist workers must not run at once.
@pytest.mark.xdist_group("make")
def test_make_wells_on_a_small_grid_writes_its_maps_and_tables_and_leaves_the_published_ones(tmp_path: Path):
    published = WELLS_RESULTS.read_text()
    r = subprocess.run(["make", "--no-print-directory", "wells", f"WELLS_DIR={tmp_path}",
                        "WELLS=aarsnes_shor_well_b", "WELL_CONTROLLERS=stiff_pi soft_torque",
                        "WELL_SPEEDS=--setpoints 4,16", "WELL_DEPTHS=--depths 2500", "WELL_WOBS=--wob 0"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert WELLS_RESULTS.read_text() == published, "make wells WELLS_DIR=... rewrote docs/results/wells.md"
    assert len(list(tmp_path.glob("well_map_*.png"))) == 4
    summary = (tmp_path / "summary.md").read_text().strip()
    assert summary == wells_table.tables(tmp_path)
    assert "| `stiff_pi` |" in summary and "| `soft_torque` |" in summary
