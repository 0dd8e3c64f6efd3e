#!/usr/bin/env bash
# Quick start: installs what is missing, builds, and runs the main job, the
# paper's two-target experiment (built-in scenario paper-two-targets).
# Extra arguments go to `entrap run`, e.g. scripts/run.sh --seed 7.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh >/dev/null
exec build/entrap run paper-two-targets "$@"
