#!/usr/bin/env bash
# Hostile-input fuzzing: every target in tests/fuzz/ with 100,000 cases
# each, in release mode, one after the other, printing cases and time per
# target. Repeatable: each target starts from a fixed seed.
#
# Usage: scripts/fuzz.sh [CASES] [TARGET...]
#   CASES   cases per target (default 100000)
#   TARGET  any of: outcome query params ros_args params_file csv urdf state_file (default all)
# Environment: DARLING_FUZZ_SEED=N runs every target from seed N instead;
# DARLING_FUZZ_CASE_LIMIT_S bounds one case (default 10 s in release; longer is a hang).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

cases="${1:-100000}"
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(outcome query params ros_args params_file csv urdf state_file)

cargo test --release --test fuzz --no-run
export DARLING_FUZZ_CASES="$cases"
start=$SECONDS
for t in "${targets[@]}"; do
  # The test prints "fuzz <target>: N cases in S s (...)".
  cargo test --release --test fuzz -q -- --exact "$t::$t" --nocapture \
    || { echo "fuzz: target $t failed" >&2; exit 1; }
done
echo "fuzz: ${#targets[@]} targets x $cases cases in $((SECONDS - start)) s"
