#!/usr/bin/env bash
# Drift-stream benchmark: DARLING (paper and improved variants) against River.
# Creates bench/river/.venv with river==0.26.1 on first use, writes the streams
# and the Rust results with the drift_streams bench, then scores River's
# learners on the same CSV files and prints the summary table.
#
# Usage: bench/river/run.sh [OUT_DIR] [SEED]   (default target/drift_streams, 0)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
out="${1:-$repo/target/drift_streams}"
seed="${2:-0}"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import river' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet river==0.26.1
fi
cd "$repo"
cargo bench --bench drift_streams -- --out "$out" --seed "$seed"
"$venv/bin/python" "$here/drift_streams.py" "$out" --seed "$seed"
