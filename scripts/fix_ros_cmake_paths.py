#!/usr/bin/env python3
"""Points the ROS 2 wheels' CMake files at this interpreter's headers.

The ros-jazzy-* wheels on PyPI were built in a manylinux container whose Python
lives under /opt/python/cp3XY-cp3XY/. Their exported CMake targets (e.g.
share/std_msgs/cmake/export_std_msgs__rosidl_generator_pyExport.cmake) still
name that interpreter's include folder and numpy's include folder:

    /opt/python/cp311-cp311/include/python3.11
    /opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include

Neither exists here, so CMake refuses to configure any interface package that
depends on them (rosidl's Python typesupport links against those targets).
This script rewrites both paths, in every *.cmake file under the prefix's
share/, to the folders of the interpreter running it. Run it with the venv's
python (numpy must import) after every install of the wheels:

    .venv/bin/python scripts/fix_ros_cmake_paths.py .venv

It is idempotent: a second run finds nothing to rewrite and changes no file.
"""

from __future__ import annotations

import argparse
import re
import sys
import sysconfig
from pathlib import Path

# The wheel builder's interpreter root: /opt/python/cp311-cp311 (or cp313t-... for
# free-threaded builds). Matched generically so a wheel rebuilt for another
# Python version is fixed too.
_BUILDER = r"/opt/python/cp3\d+-cp3\d+t?"
_PYVER = r"python3\.\d+t?"
# The two patterns do not overlap (numpy's ends in /include after site-packages,
# Python's follows the root directly), so the order of substitution does not matter.
NUMPY_INCLUDE = re.compile(_BUILDER + r"/lib/" + _PYVER + r"/site-packages/numpy/(?:_core|core)/include")
PYTHON_INCLUDE = re.compile(_BUILDER + r"/include/" + _PYVER)


def local_includes() -> tuple[str, str]:
    """This interpreter's Python.h folder and numpy's C headers folder."""
    python_include = sysconfig.get_paths()["include"]
    if not (Path(python_include) / "Python.h").is_file():
        sys.exit(f"fix_ros_cmake_paths: no Python.h in {python_include} (install the Python headers)")
    try:
        import numpy
    except ImportError:
        sys.exit("fix_ros_cmake_paths: numpy does not import; run me with the venv's python")
    return python_include, numpy.get_include()


def fix_file(path: Path, python_include: str, numpy_include: str) -> tuple[bool, bool]:
    """Rewrites one file in place; returns (changed, still names /opt/python/)."""
    text = path.read_text(encoding="utf-8")
    if "/opt/python/" not in text:  # cheap pre-check: almost every file has nothing to fix
        return False, False
    new = NUMPY_INCLUDE.sub(lambda _: numpy_include, text)
    new = PYTHON_INCLUDE.sub(lambda _: python_include, new)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text, "/opt/python/" in new


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("prefix", type=Path, help="the ROS prefix, i.e. the venv (e.g. .venv)")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing when all is well")
    args = parser.parse_args()

    share = args.prefix / "share"
    if not share.is_dir():
        sys.exit(f"fix_ros_cmake_paths: {share} does not exist; install the ros-jazzy-* wheels first")
    python_include, numpy_include = local_includes()

    changed, leftovers = [], []
    for path in sorted(share.rglob("*.cmake")):
        was_changed, left = fix_file(path, python_include, numpy_include)
        if was_changed:
            changed.append(path)
        if left:
            leftovers.append(path)

    # Anything that still names the builder's interpreter would break a build later:
    # say so now rather than in the middle of a CMake configure.
    if leftovers:
        listing = "\n  ".join(str(p) for p in leftovers)
        sys.exit(f"fix_ros_cmake_paths: paths under /opt/python/ remain in:\n  {listing}")
    if changed or not args.quiet:
        print(
            f"fix_ros_cmake_paths: {len(changed)} file(s) rewritten under {share} "
            f"(Python {python_include}, numpy {numpy_include})"
        )


if __name__ == "__main__":
    main()
