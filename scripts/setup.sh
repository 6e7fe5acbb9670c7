#!/usr/bin/env bash
# Set up a fresh machine: system OpenGL (OSMesa), a virtual environment, the package.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

if ! ldconfig -p 2>/dev/null | grep -q libOSMesa; then
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
    echo "installing libosmesa6 (off-screen OpenGL for MuJoCo)"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libosmesa6 >/dev/null
  else
    echo "error: OSMesa is missing. Install it as root: apt-get install libosmesa6" >&2
    echo "       (or, on a GPU machine, set MUJOCO_GL=egl with working EGL drivers)" >&2
    [ "${MUJOCO_GL:-osmesa}" = "egl" ] || exit 1
  fi
fi

# Chromium for the report's browser test (tests/export/test_report.py); optional: without it
# that test is skipped and says why.
if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
    echo "installing chromium (the report's browser test; optional)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1 || echo "note: chromium not installed; the browser test will be skipped"
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/pip" install -q --upgrade pip
# torch is pinned: an unpinned torch pulls a multi-GB CUDA build.
"$VENV/bin/pip" install -q "torch==2.13.0"
"$VENV/bin/pip" install -q -e ".[dev]"
touch "$VENV/.installed"
