#!/usr/bin/env bash
# The test command: set up the environment (first run) and run the test suite.
# Extra arguments go to pytest (e.g. `scripts/test.sh -m slow` for the long cases).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="$("$ROOT/scripts/setup_env.sh" | tail -n 1)"
cd "$ROOT"
exec "$PY" -m pytest -q "$@"
