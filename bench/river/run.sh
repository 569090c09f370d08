#!/usr/bin/env bash
# Drift-stream benchmark: DARLING (paper and improved variants) against River.
# Creates bench/river/.venv with river==0.26.1 on first use.
#
#   bench/river/run.sh heldout [DIR]  # River's generators and data sets, 10 seeds
#                                     # (default DIR target/drift_heldout)
#   bench/river/run.sh tuning [DIR]   # the four tuning streams, seeds 0 and 1
#                                     # (default DIR target/drift_streams)
#   bench/river/run.sh [all]          # both, held-out first
#
# Held-out: heldout.py writes the streams, the drift_streams bench replays them
# prequentially (both variants), then the River peers run in JOBS processes
# (default 2), and heldout.py prints the table (DIR/results_heldout.md).
# Tuning: the bench writes the streams and scores both variants by the three
# protocols, then drift_streams.py scores the peers the same way and prints
# the tables (DIR/results_tuning.md).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
what="${1:-all}"
jobs="${JOBS:-2}"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import river' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet river==0.26.1
fi
py="$venv/bin/python"
cd "$repo"
cargo bench --no-run --bench drift_streams >/dev/null 2>&1 || cargo bench --no-run --bench drift_streams

heldout() {
    local out="$1" start
    start=$(date +%s)
    "$py" "$here/heldout.py" generate "$out"
    cargo bench --bench drift_streams -- --replay "$out"
    "$py" "$here/heldout.py" score "$out" --jobs "$jobs"
    "$py" "$here/heldout.py" table "$out"
    echo "held-out run: $(( $(date +%s) - start )) s wall"
}

tuning() {
    local out="$1"
    cargo bench --bench drift_streams -- --out "$out" --seeds 0,1
    "$py" "$here/drift_streams.py" score "$out" --jobs "$jobs"
    "$py" "$here/drift_streams.py" table "$out"
}

case "$what" in
    heldout) heldout "${2:-$repo/target/drift_heldout}" ;;
    tuning) tuning "${2:-$repo/target/drift_streams}" ;;
    all)
        heldout "$repo/target/drift_heldout"
        tuning "$repo/target/drift_streams"
        ;;
    *) echo "usage: $0 [heldout|tuning|all] [DIR]" >&2; exit 2 ;;
esac
