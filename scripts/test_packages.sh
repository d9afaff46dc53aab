#!/usr/bin/env bash
# The test-only system packages that no registry package can replace: ip(8), which brings up
# `lo` in the graph tests' network namespace, OpenSSL with pkg-config for the DDS Security
# build, and Chromium with its chromedriver (the same Debian version, at /usr/bin) for the web
# panel's browser tests (tests/ros/test_panel.py). Installed from Debian's packages when missing and this runs as root; otherwise the
# tests that need them skip, except under CI=true, where a missing one fails the run.
set -euo pipefail
need=()
command -v ip >/dev/null || need+=(iproute2)
command -v pkg-config >/dev/null || need+=(pkg-config)
pkg-config --exists openssl 2>/dev/null || need+=(libssl-dev)
[ -x /usr/bin/chromium ] || need+=(chromium)
[ -x /usr/bin/chromedriver ] || need+=(chromium-driver)
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
  echo "test packages: installing ${need[*]} (Debian)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
elif [ "${CI:-}" = true ]; then
  echo "test packages: missing ${need[*]} and not root: cannot install them" >&2
  exit 1
else
  echo "test packages: missing ${need[*]} (install them as root); the tests that need them skip" >&2
fi
