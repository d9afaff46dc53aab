"""Where the repository is, for the tools that run its binaries and write under its bags/
(bench, soak). The package is installed editable from ros_ws/src/drill_experiments, so this
file's path is inside the work tree."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[4]
