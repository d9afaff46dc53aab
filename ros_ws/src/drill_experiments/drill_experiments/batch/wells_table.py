"""The benchmark of the industry's controllers on the published wells: per controller and well,
the share of each stick-slip map free of stick-slip, and the stick-slip-free envelope (the
lowest speed from which the map is free, at each depth off bottom and each weight on bit on
bottom).

Reads the CSVs `drill_sim map` writes for a distributed string
(`well_map_<params>_<controller>_<depth|wob>.csv`) and prints Markdown, so the published tables
are regenerated from real maps: the maps of `make wells` (its default directory, bags/wells)
also go to docs/results/wells.md.

    python -m drill_experiments.batch.wells_table bags/wells
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from .. import results
from ..repo import ROOT

DEFAULT_DIR = ROOT / "bags" / "wells"
LEGEND = ("Maps and grids: [wells.md](../wells.md#stick-slip-maps-of-the-wells). "
          "A cell is stick-slip when the bit sticks (|ω_bit| < 0.1 rad/s) or SSI > 0.5 in the "
          "window. Speeds in rpm; \"none\" = stick-slip even at the grid's highest speed.")

# The source's own PI first, then the field's baselines, then the thesis's proposal.
CONTROLLERS = ["pid_motor", "stiff_pi", "soft_torque", "ztorque", "gain_scheduled"]
AXES = {"depth": "off bottom", "wob": "on bottom"}
RPM = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class Row:
    setpoint: float
    depth: float
    wob: float
    severity: float
    stick_slip: bool


@dataclass(frozen=True)
class WellMap:
    rows: list[Row]
    axis: str

    @property
    def free(self) -> int:
        return sum(not r.stick_slip for r in self.rows)

    def summary(self) -> str:
        n = len(self.rows)
        worst = max(r.severity for r in self.rows)
        return f"{100 * self.free / n:.0f} % ({self.free}/{n}), {worst:.2f}"

    def _key(self, r: Row) -> float:
        return r.depth if self.axis == "depth" else r.wob

    def grid(self) -> list[str]:
        """The map as a Markdown table: a row per depth (or WOB), a column per speed [rpm]."""
        speeds = sorted({r.setpoint for r in self.rows})
        head = "| " + ("depth" if self.axis == "depth" else "WOB") + " \\ rpm | " + " | ".join(
            rpm_label(sp) for sp in speeds) + " |"
        lines = [head, "|---|" + "---|" * len(speeds)]
        for v in sorted({self._key(r) for r in self.rows}):
            cells = {r.setpoint: r for r in self.rows if self._key(r) == v}
            label = f"{v:.0f} m" if self.axis == "depth" else f"{v / 1e3:.0f} kN"
            lines.append(f"| {label} | " + " | ".join(
                (f"**{cells[sp].severity:.2f}**" if cells[sp].stick_slip else f"{cells[sp].severity:.2f}")
                if sp in cells else "-" for sp in speeds) + " |")
        return lines

    def envelope(self) -> list[tuple[float, float | None]]:
        """Per value of the second axis, the lowest setpoint [rad/s] from which every higher one
        of the grid is free of stick-slip (None if the highest is not)."""
        key = (lambda r: r.depth) if self.axis == "depth" else (lambda r: r.wob)
        out = []
        for v in sorted({key(r) for r in self.rows}):
            row = sorted((r for r in self.rows if key(r) == v), key=lambda r: r.setpoint)
            last = max((i for i, r in enumerate(row) if r.stick_slip), default=-1)
            out.append((v, row[last + 1].setpoint if last + 1 < len(row) else None))
        return out


def read_map(path: Path) -> WellMap:
    """Reads one well map CSV; the error names the file and line of a malformed row."""
    axis = path.stem.rsplit("_", 1)[-1]
    if axis not in AXES:
        raise ValueError(f"{path}: the file name does not end in _depth or _wob")
    with path.open(newline="") as f:
        lines = [(n, l) for n, l in enumerate(f, start=1) if not l.startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no header line")
    rows = []
    for (n, _), r in zip(lines[1:], csv.DictReader([l for _, l in lines])):
        try:
            if r["stick_slip"] not in ("true", "false"):
                raise ValueError(f"stick_slip {r['stick_slip']!r}")
            rows.append(Row(float(r["setpoint"]), float(r["depth"]), float(r["wob"]),
                            float(r["severity"]), r["stick_slip"] == "true"))
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}:{n}: not a well map row ({e})") from None
    if not rows:
        raise ValueError(f"{path}: no cells")
    return WellMap(rows, axis)


def read_all(directory: Path) -> dict[str, dict[str, dict[str, WellMap]]]:
    """{well stem: {axis: {controller: map}}}"""
    paths = sorted(directory.glob("well_map_*.csv"))
    if not paths:
        raise ValueError(f"{directory}: no well_map_*.csv files (run `make wells` first)")
    out: dict[str, dict[str, dict[str, WellMap]]] = {}
    for p in paths:
        stem, axis = p.stem[len("well_map_"):].rsplit("_", 1)
        controller = next((c for c in CONTROLLERS if stem.endswith(f"_{c}")), None)
        if controller is None:
            raise ValueError(f"{p}: no known controller in the file name")
        well = stem[: -len(controller) - 1]
        out.setdefault(well, {}).setdefault(axis, {})[controller] = read_map(p)
    return out


def rpm_label(sp: float | None) -> str:
    """A setpoint [rad/s] as the table shows it: whole rpm, or "none"."""
    return "none" if sp is None else f"{sp * RPM:.0f}"


def tables(directory: Path) -> str:
    maps = read_all(directory)
    columns = [(w, a) for w in sorted(maps) for a in AXES if a in maps[w]]
    head = "| controller | " + " | ".join(f"`{w}` {AXES[a]}" for w, a in columns) + " |"
    body = [head, "|---|" + "---|" * len(columns)]
    for c in CONTROLLERS:
        if any(c in maps[w][a] for w, a in columns):
            body.append(f"| `{c}` | " + " | ".join(
                maps[w][a][c].summary() if c in maps[w][a] else "-" for w, a in columns) + " |")
    parts = ["Free of stick-slip (share of the map, worst SSI):", "", *body]
    for w, a in columns:
        some = next(iter(maps[w][a].values()))
        values = [v for v, _ in some.envelope()]
        unit = [f"{v:.0f} m" for v in values] if a == "depth" else [f"{v / 1e3:.0f} kN" for v in values]
        parts += ["", f"Lowest stick-slip-free speed [rpm], `{w}` {AXES[a]}:", "",
                  "| controller | " + " | ".join(unit) + " |", "|---|" + "---|" * len(unit)]
        for c in CONTROLLERS:
            if c in maps[w][a]:
                env = maps[w][a][c].envelope()
                if [v for v, _ in env] != values:
                    raise ValueError(f"{w} {a}: the {c} map has another grid than the others")
                parts.append(f"| `{c}` | " + " | ".join(rpm_label(sp) for _, sp in env) + " |")
    parts += ["", "## The maps", "",
              "Severity SSI per cell, speed across and depth or WOB down; **bold**: stick-slip."]
    for w, a in columns:
        for c in CONTROLLERS:
            if c in maps[w][a]:
                parts += ["", f"`{c}` on `{w}`, {AXES[a]}:", "", *maps[w][a][c].grid()]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("directory", type=Path, help="directory of well_map_*.csv files from `drill_sim map`")
    a = ap.parse_args(argv)
    try:
        text = tables(a.directory)
        print(text)
        results.publish("wells.md", "wells", __spec__.name, LEGEND + "\n\n" + text, a.directory, DEFAULT_DIR)
    except (OSError, ValueError) as e:
        print(f"wells_table: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
