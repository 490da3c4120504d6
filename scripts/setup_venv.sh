#!/usr/bin/env bash
# Create .venv/ at the repository root (if missing) and install the pinned dependencies and the
# four ament_python packages in editable mode. Idempotent: a second run only checks the pins
# (and byte-compiles what changed).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$python" -m venv .venv
fi
stamp=.venv/.installed-requirements
if [ ! -f "$stamp" ] || ! cmp -s requirements.txt "$stamp"; then
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
  cp requirements.txt "$stamp"
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
  -e src/tailsitter_sim -e src/tailsitter_wnn_id -e src/tailsitter_awpid -e src/tailsitter_bringup
# Byte-compile the four packages, as pip does for a regular install (an editable one is left as
# source): a campaign's Ray workers, the ROS nodes and the CLI then read the byte code at every
# start even where PYTHONDONTWRITEBYTECODE keeps Python from caching it (0.2-0.45 s of CPU of
# each worker's start; docs/campaigns.md, Benchmark). A module edited since is compiled afresh.
.venv/bin/python -m compileall -q src
