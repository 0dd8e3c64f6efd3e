#!/usr/bin/env bash
# The soak: every built-in scenario x every controller x N seeds and N random
# scenes, each run checked step by step against the property tests'
# invariants and its indicators computed online and from its trace (they
# must agree). Prints the tally; exit 1 on any violation.
# Usage: scripts/soak.sh [N] [STEPS]   (default 1000 seeds, 300 steps per run)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh >/dev/null
exec build/tests/entrap_soak "${1:-1000}" "${2:-300}"
