"""Reading the CSV time series that ``drill_sim run --csv`` writes."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REQUIRED = ("t", "omega_top", "omega_bit", "twist", "tob", "motor_torque", "wob")


@dataclass
class Run:
    """Columns of one run as arrays, keyed by CSV header name (SI units)."""

    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns


def read_run(path: str | Path) -> Run:
    """Loads a drill_sim CSV; a missing column or a bad cell names the line."""
    path = Path(path)
    with path.open(newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise ValueError(f"{path}: empty file, expected a CSV header") from None
        missing = [c for c in REQUIRED if c not in header]
        if missing:
            raise ValueError(f"{path}:1: missing columns {', '.join(missing)}")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            try:
                rows.append([float(c) for c in row])
            except ValueError:
                raise ValueError(f"{path}:{lineno}: non-numeric cell in {row!r}") from None
            if len(row) != len(header):
                raise ValueError(f"{path}:{lineno}: {len(row)} cells, header has {len(header)}")
    data = np.asarray(rows, dtype=float).reshape(-1, len(header))
    return Run({name: data[:, i] for i, name in enumerate(header)})
