#!/usr/bin/env bash
# Overload benchmark of the feasibility node: OVERLOAD_RUNS (10) runs of
# scripts/soak.sh in which two publishers are asked for OVERLOAD_RATE
# (40,000) outcomes/s each for OVERLOAD_SECONDS (5), more than they reach,
# so each publishes as fast as the node lets it: open loop, it falls behind
# its schedule rather than slowing down, and its writes wait while the
# node's keep-all reader holds its send window unacknowledged (push-back);
# plus 100 calls/s. Per run it prints what the publishers sent and reached
# and what the node journaled; the runs pass when sent = journaled in every
# one. The soak's other verdicts (latency, memory, rate held) are in each
# run's summary but are not this benchmark's criterion.
#
# Usage: scripts/overload.sh   (root; OVERLOAD_OUT=target/overload/<time>)
set -uo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
runs="${OVERLOAD_RUNS:-10}"
out="${OVERLOAD_OUT:-target/overload/$(date -u +%Y%m%dT%H%M%SZ)}"
mkdir -p "$out"
fail=0
for i in $(seq "$runs"); do
  SOAK_SECONDS="${OVERLOAD_SECONDS:-5}" SOAK_RATE="${OVERLOAD_RATE:-40000}" SOAK_QUERY_RATE=100 \
    SOAK_IDLE_SECONDS=2 SOAK_OUT="$out/run$i" scripts/soak.sh >"$out/run$i.log" 2>&1
  line=$(grep "no outcome lost" "$out/run$i/summary.txt" 2>/dev/null || echo "FAIL no summary (see $out/run$i.log)")
  rates=$(grep -o "= [0-9.]*/s" "$out/run$i/summary.txt" 2>/dev/null | head -2 | tr '\n' ' ')
  echo "run $i: $line; publishers reached ${rates:-?}" | tee -a "$out/overload.txt"
  [[ "$line" == PASS* ]] || fail=1
done
exit "$fail"
