"""Shared fixtures: the repo root and a scratch directory laid out like it."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def repo_root() -> Path:
    return ROOT


@pytest.fixture
def scratch(tmp_path: Path) -> Path:
    """A working directory where README commands can run without touching the repo's bags/."""
    (tmp_path / "params").symlink_to(ROOT / "params")
    (tmp_path / "bags").mkdir()
    return tmp_path


@pytest.fixture(autouse=True)
def _binaries_on_path(monkeypatch):
    # `make test` puts target/release first on PATH; a bare `pytest` run gets the same.
    release = ROOT / "target" / "release"
    if shutil.which("drill_sim") is None and (release / "drill_sim").exists():
        monkeypatch.setenv("PATH", f"{release}{os.pathsep}{os.environ['PATH']}")
