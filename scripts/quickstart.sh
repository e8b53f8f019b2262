#!/usr/bin/env bash
# Quick start: set up the environment (first run), run the default scenario end to end through the
# ROS 2 node graph, record a bag and write plots + metrics.
#   scripts/quickstart.sh [SCENARIO.yaml] [extra run_scenario.py options]
# Output: out/<scenario>/bag (rosbag2, MCAP), out/<scenario>/plots/*.png, out/<scenario>/metrics.json
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="$("$ROOT/scripts/setup_env.sh" | tail -n 1)"
SCENARIO="${1:-$ROOT/config/scenarios/default.yaml}"
shift || true
NAME="$(basename "$SCENARIO" .yaml)"
OUT="$ROOT/out/$NAME"
rm -rf "$OUT/bag"
mkdir -p "$OUT"
"$PY" "$ROOT/scripts/run_scenario.py" "$SCENARIO" --bag "$OUT/bag" "$@"
"$PY" "$ROOT/scripts/analyse_bag.py" "$OUT/bag" --json "$OUT/metrics.json" --plot "$OUT/plots"
echo "bag: $OUT/bag   plots: $OUT/plots   metrics: $OUT/metrics.json"
