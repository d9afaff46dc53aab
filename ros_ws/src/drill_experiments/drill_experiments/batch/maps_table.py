"""The side-by-side table of stick-slip maps: one row per controller, per map the share of the
grid free of stick-slip, the worst severity and the cells where the bit stalled at the load.

Reads the CSVs `drill_sim map` writes (`map_<params>_<controller>[_rest].csv`) and prints
Markdown, so the published table is regenerated from real maps, never typed in: the maps of
`make maps` (its default directory, bags/maps) also go to docs/results/maps.md, which the docs
link to.

    python -m drill_experiments.batch.maps_table bags/maps
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

from .. import results
from ..repo import ROOT

# The order a reader compares them in: the thesis's proposal first, then the field's baselines,
# then the simpler loops.
DEFAULT_DIR = ROOT / "bags" / "maps"
# Above the published table: what a cell says, and where the grids and columns are explained.
LEGEND = ("Each cell: share of the grid free of stick-slip, worst severity, cells with a stall at the "
          "load. The grids and columns: [controllers.md](../controllers.md#stick-slip-maps).")

CONTROLLERS = ["gain_scheduled", "pid_bit", "stiff_pi", "soft_torque", "ztorque", "pid_motor", "open_loop"]


@dataclass(frozen=True)
class MapSummary:
    cells: int
    free: int
    worst: float
    stalls: int

    def cell(self) -> str:
        return f"{100 * self.free / self.cells:.0f} % ({self.free}/{self.cells}), {self.worst:.2f}, {self.stalls}"


def summarise(path: Path) -> MapSummary:
    """Reads one map CSV; the error names the file and line of a malformed row."""
    with path.open(newline="") as f:
        lines = [(n, l) for n, l in enumerate(f, start=1) if not l.startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no header line")
    reader = csv.DictReader([l for _, l in lines])
    rows = []
    for (n, _), row in zip(lines[1:], reader):
        try:
            rows.append((row["stick_slip"] == "true", float(row["severity"]), float(row["stall_time"])))
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}:{n}: not a map row ({e})") from None
    if not rows:
        raise ValueError(f"{path}: no cells")
    return MapSummary(
        cells=len(rows),
        free=sum(not s for s, _, _ in rows),
        worst=max(sev for _, sev, _ in rows),
        stalls=sum(st > 0 for _, _, st in rows),
    )


def table(directory: Path) -> str:
    maps = sorted(directory.glob("map_*.csv"))
    if not maps:
        raise ValueError(f"{directory}: no map_*.csv files (run `make maps` first)")
    columns: dict[str, dict[str, MapSummary]] = {}
    for p in maps:
        stem = p.stem[len("map_"):]
        controller = next((c for c in CONTROLLERS if f"_{c}" in f"_{stem}"), None)
        if controller is None:
            raise ValueError(f"{p}: no known controller in the file name")
        column = stem.replace(f"_{controller}", "", 1) or "defaults"
        columns.setdefault(column, {})[controller] = summarise(p)
    names = sorted(columns, key=lambda c: (c.replace("_rest", ""), c.endswith("_rest")))
    head = "| controller | " + " | ".join(f"`{n}`" for n in names) + " |"
    rule = "|---|" + "---|" * len(names)
    body = []
    for c in CONTROLLERS:
        if any(c in columns[n] for n in names):
            body.append(
                f"| `{c}` | "
                + " | ".join(columns[n][c].cell() if c in columns[n] else "-" for n in names)
                + " |"
            )
    return "\n".join([head, rule, *body])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("directory", type=Path, help="directory of map_*.csv files from `drill_sim map`")
    a = ap.parse_args(argv)
    try:
        text = table(a.directory)
        print(text)
        results.publish("maps.md", "maps", __spec__.name, LEGEND + "\n\n" + text, a.directory, DEFAULT_DIR)
    except (OSError, ValueError) as e:
        print(f"maps_table: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
