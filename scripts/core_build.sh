#!/usr/bin/env bash
# The pure core builds alone: `--no-default-features` compiles the learner,
# the gripper model and the CSV readers, and pulls in none of the adapters'
# heavy dependencies (tokio, RustDDS, ros2-client, SQLite, plotters).
# Usage: scripts/core_build.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --no-default-features --lib
adapters='tokio|rustdds|ros2-client|rusqlite|libsqlite3-sys|plotters'
found="$(cargo tree --no-default-features -e normal,build --prefix none | grep -E "^($adapters) " || true)"
if [[ -n "$found" ]]; then
  echo "core_build: --no-default-features still depends on:" >&2
  sort -u <<<"$found" >&2
  exit 1
fi
echo "core_build: the core builds without $adapters" >&2
