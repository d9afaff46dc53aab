"""Stick-slip maps and scenarios as a user runs them: `drill_sim map`, `drill_sim scenario`,
`make maps` and its published table (docs/results/maps.md), which must be what `make maps` prints."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from drill_experiments.batch import maps_table

MAPS_RESULTS = ROOT / "docs" / "results" / "maps.md"


def drill_sim(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["drill_sim", *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def test_map_writes_csv_and_png_and_its_summary_matches_the_table(tmp_path: Path):
    out = tmp_path / "maps"
    for c in ["stiff_pi", "gain_scheduled"]:
        r = drill_sim("map", "--params", str(ROOT / "params/field.yaml"), "--controller", c,
                      "--setpoints", "3,6,9", "--mu", "0.2,0.4", "--out", str(out), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        csv_path = out / f"map_field_{c}.csv"
        png = out / f"map_field_{c}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
        cells = rows(csv_path)
        assert len(cells) == 6
        free = sum(r["stick_slip"] == "false" for r in cells)
        # The Rust summary line and the Python table agree on the same file.
        assert f"free of stick-slip {free}/6" in r.stdout
        s = maps_table.summarise(csv_path)
        assert (s.cells, s.free) == (6, free)
        assert s.worst == max(float(r["severity"]) for r in cells)
    table = maps_table.table(out)
    assert table.splitlines()[0] == "| controller | `field` |"
    assert table.splitlines()[2].startswith("| `gain_scheduled` |")
    stiff = maps_table.summarise(out / "map_field_stiff_pi.csv")
    assert stiff.free < 6, "stiff_pi should stick and slip somewhere in this grid"


def test_map_refuses_bad_grids_with_the_flag_named(tmp_path: Path):
    for args, flag in [(["--mu", "0.4,0.2"], "--mu"), (["--setpoints", "0,3"], "--setpoints"),
                       (["--brake-force", "1000"], "--brake-force")]:
        r = drill_sim("map", "--params", str(ROOT / "params/lab_rig.yaml"), *args,
                      "--out", str(tmp_path), cwd=tmp_path)
        assert r.returncode == 2, (args, r.stderr)
        assert flag in r.stderr, r.stderr
    assert not list(tmp_path.glob("map_*")), "a refused map must write nothing"


def test_maps_table_names_the_line_of_a_malformed_row(tmp_path: Path):
    p = tmp_path / "map_field_stiff_pi.csv"
    p.write_text("# comment\nsetpoint,severity,stall_time,stick_slip\n3,0.1,0,false\n4,oops,0,true\n")
    with pytest.raises(ValueError, match=r"map_field_stiff_pi.csv:4"):
        maps_table.summarise(p)
    r = subprocess.run([sys.executable, "-m", "drill_experiments.batch.maps_table", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and ":4:" in r.stderr


def test_scenario_all_writes_five_csvs_and_plots(tmp_path: Path):
    r = drill_sim("scenario", "all", "--params", str(ROOT / "params/field.yaml"),
                  "--out", str(tmp_path), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = ["open_loop_load_2s", "open_loop_startup", "closed_loop_startup", "closed_loop_load_2s",
             "closed_loop_load_2s_20s"]
    for n in names:
        assert (tmp_path / f"{n}.png").stat().st_size > 10_000
        header = (tmp_path / f"{n}.csv").open().readline()
        assert header.startswith("t,omega_top,omega_bit,twist,tob,motor_torque,wob")
    assert "stick-slip: yes" in r.stdout.split("scenario open_loop_startup")[0]
    assert r.stdout.count("stick-slip: no") == 4
    bad = drill_sim("scenario", "no_such_scenario", cwd=tmp_path)
    assert bad.returncode == 2 and "closed_loop_load_2s" in bad.stderr


# `make` runs `make setup`, which two pytest-xdist workers must not run at once.
@pytest.mark.xdist_group("make")
def test_published_maps_table_is_what_make_maps_prints(tmp_path: Path):
    published = MAPS_RESULTS.read_text()
    r = subprocess.run(["make", "--no-print-directory", "maps", f"MAPS_DIR={tmp_path}"], cwd=ROOT,
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    # A run into another directory leaves the published table alone.
    assert MAPS_RESULTS.read_text() == published, "make maps MAPS_DIR=... rewrote docs/results/maps.md"
    summary = (tmp_path / "summary.md").read_text().strip()
    table = "\n".join(l for l in published.splitlines() if l.startswith("|"))
    assert table == summary, "docs/results/maps.md differs from `make maps`; run `make maps` to rewrite it"
    assert len(list(tmp_path.glob("map_*.png"))) == 21
