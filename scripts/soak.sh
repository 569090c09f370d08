#!/usr/bin/env bash
# Soak test of the feasibility node: two publishers at SOAK_RATE outcomes/s
# each plus SOAK_QUERY_RATE feasibility calls/s for SOAK_SECONDS, against the
# release node with its durable state, over loopback in a private network
# namespace. Checks, in one run:
#   * no outcome lost: every outcome sent is in the node's journal after a
#     clean shutdown (counted per source with `darling export`);
#   * memory flat: the node's RSS at the end of the load within 10 % of its
#     RSS SOAK_RSS_REF_S seconds into the load;
#   * latency: the service's p99 during the load (trees rebuilding) at most
#     1.2x its p99 when idle (no outcomes, no rebuilds), the idle reference
#     being the lower p99 of an idle phase before and one after the load;
#   * load held: each publisher and the prober reached 99 % of its rate.
# Prints PASS/FAIL per criterion and exits 1 when any fails.
#
# Usage: scripts/soak.sh   (root; knobs: SOAK_SECONDS=60 SOAK_RATE=2500
#        SOAK_QUERY_RATE=200 SOAK_IDLE_SECONDS=10 SOAK_RSS_REF_S=10
#        SOAK_OUT=target/soak/<time> SOAK_FIFO=0; SOAK_SECONDS=10 is the
#        short variant; SOAK_FIFO=1 runs every process of the soak under
#        chrt -f 20, so other work on the machine cannot preempt it;
#        SOAK_NODE_PREFIX and SOAK_NODE_ARGS are for profiling)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
SECONDS_LOAD="${SOAK_SECONDS:-60}"
RATE="${SOAK_RATE:-2500}"
QRATE="${SOAK_QUERY_RATE:-200}"
IDLE="${SOAK_IDLE_SECONDS:-10}"
RSS_REF="${SOAK_RSS_REF_S:-10}"
if (( RSS_REF * 2 > SECONDS_LOAD )); then RSS_REF=$(( SECONDS_LOAD / 2 )); fi

if [[ -z "${DARLING_SOAK_IN_NETNS:-}" ]]; then
  [[ "$(id -u)" == 0 ]] || { echo "soak: must run as root (unshare -n)" >&2; exit 1; }
  cargo build --release --bin feasibility_node --bin darling --example soak_load
  export SOAK_OUT="${SOAK_OUT:-target/soak/$(date -u +%Y%m%dT%H%M%SZ)}"
  export DARLING_SOAK_IN_NETNS=1
  exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && exec "$0"' "${BASH_SOURCE[0]}"
fi

export ROS_DOMAIN_ID=87 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
out="$SOAK_OUT"
rm -rf "$out"
mkdir -p "$out"
load=target/release/examples/soak_load
run=()
[[ "${SOAK_FIFO:-0}" == 1 ]] && run=(chrt -f 20)
now_us() { date +%s%6N; }
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

echo "soak: ${SECONDS_LOAD} s, 2 publishers x ${RATE}/s, ${QRATE} calls/s, idle phases ${IDLE} s; output in $out"
# SOAK_NODE_PREFIX wraps the node (e.g. a profiler); SOAK_NODE_ARGS adds --ros-args.
# shellcheck disable=SC2086
"${run[@]}" ${SOAK_NODE_PREFIX:-} target/release/feasibility_node --ros-args --log-level warn \
  -p state_dir:="$out/state" ${SOAK_NODE_ARGS:-} 2>"$out/node.log" &
node=$!
pids+=("$node")
# RSS (KiB) and CPU time (clock ticks, user + system) of the node twice a
# second, from /proc.
( while [[ -r /proc/$node/status ]]; do
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$node/status" 2>/dev/null) || break
    cpu=$(awk '{print $14 + $15}' "/proc/$node/stat" 2>/dev/null) || break
    [[ -n "$rss" ]] && echo "$(now_us) $rss $cpu"
    sleep 0.5
  done ) >"$out/rss.txt" &
pids+=("$!")

"${run[@]}" "$load" --domain "$ROS_DOMAIN_ID" probe --rate "$QRATE" \
  --out-calls "$out/calls.csv" --out-diag "$out/diag.csv" 2>"$out/probe.log" &
probe=$!
pids+=("$probe")
for _ in $(seq 300); do
  [[ -s "$out/calls.csv" ]] && (( $(wc -l <"$out/calls.csv") > 2 )) && break
  kill -0 "$probe" 2>/dev/null || { echo "soak: the prober stopped: $(cat "$out/probe.log")" >&2; exit 1; }
  sleep 0.1
done
# Two seconds of warm-up calls, then the idle phase, then the load.
idle1_start=$(( $(now_us) + 2000000 ))
start_ms=$(( idle1_start / 1000 + IDLE * 1000 ))
pubs=()
for s in a b; do
  seed=1; [[ $s == b ]] && seed=2
  "${run[@]}" "$load" --domain "$ROS_DOMAIN_ID" publish --source "soak_$s" --rate "$RATE" \
    --seconds "$SECONDS_LOAD" --start-at "$start_ms" --seed "$seed" \
    --out "$out/pub_$s.txt" 2>"$out/pub_$s.log" &
  pubs+=("$!")
  pids+=("$!")
done

# Wait for both publishers to finish publishing.
deadline=$(( start_ms / 1000 + SECONDS_LOAD + 120 ))
while [[ ! -s "$out/pub_a.txt" || ! -s "$out/pub_b.txt" ]]; do
  (( $(date +%s) < deadline )) || { echo "soak: the publishers did not finish" >&2; exit 1; }
  for p in "${pubs[@]}"; do
    kill -0 "$p" 2>/dev/null || [[ -s "$out/pub_a.txt" && -s "$out/pub_b.txt" ]] ||
      { echo "soak: a publisher stopped: $(cat "$out"/pub_*.log)" >&2; exit 1; }
  done
  sleep 0.2
done
kv() { awk -F= -v k="$2" '$1 == k {print $2}' "$1"; }
sent_total=$(( $(kv "$out/pub_a.txt" sent) + $(kv "$out/pub_b.txt" sent) ))

# Drain: until the node reports every sent outcome learned (or 60 s pass),
# then until no tree is building, then the second idle phase.
drained=no
for _ in $(seq 600); do
  last=$(tail -n 1 "$out/diag.csv")
  IFS=, read -r _ accepted _ backlog _ _ building <<<"$last"
  if [[ "$accepted" == "$sent_total" && "$backlog" == 0 && "$building" == 0 ]]; then drained=yes; break; fi
  sleep 0.1
done
sleep 1.5
idle2_start=$(now_us)
sleep "$IDLE"
idle2_end=$(now_us)
# CPU seconds of the load generators (user + system), before they stop.
cpu_s() { awk -v hz="$(getconf CLK_TCK)" '{printf "%.1f", ($14 + $15) / hz}' "/proc/$1/stat"; }
gen_cpu="publishers $(cpu_s "${pubs[0]}") s and $(cpu_s "${pubs[1]}") s, prober $(cpu_s "$probe") s"
kill -INT "$probe"; wait "$probe" || true
for p in "${pubs[@]}"; do kill -INT "$p" 2>/dev/null || true; wait "$p" || true; done
kill -INT "$node" 2>/dev/null || true
node_rc=0; wait "$node" || node_rc=$?
pids=()

target/release/darling export --state-dir "$out/state" --out "$out/export" 2>"$out/export.log" ||
  echo "soak: darling export failed: $(cat "$out/export.log")" >&2
committed() {
  awk -F, -v s="$1" 'NR > 1 && $2 == "outcome" && $3 == s {n++} END {print n + 0}' "$out/export/journal.csv" 2>/dev/null ||
    echo 0
}

pub_start=$(( $(kv "$out/pub_a.txt" start_us) > $(kv "$out/pub_b.txt" start_us) ? $(kv "$out/pub_a.txt" start_us) : $(kv "$out/pub_b.txt" start_us) ))
pub_end=$(( $(kv "$out/pub_a.txt" end_us) < $(kv "$out/pub_b.txt" end_us) ? $(kv "$out/pub_a.txt" end_us) : $(kv "$out/pub_b.txt" end_us) ))

# Latency of the calls sent in [from, to): count, calls/s, p50, p99, max, not ok.
window() {
  awk -F, -v from="$1" -v to="$2" 'NR > 1 && $1 >= from && $1 < to {print $2, ($4 == "ok" ? 0 : 1)}' "$out/calls.csv" |
    sort -n | awk -v ms="$(( ($2 - $1) / 1000 ))" '
      {v[NR] = $1; bad += $2}
      END {
        if (NR == 0) { print "0 0 0 0 0 0"; exit }
        i50 = int(NR * 0.50 + 0.999999); i99 = int(NR * 0.99 + 0.999999)
        printf "%d %.1f %d %d %d %d\n", NR, NR * 1000 / ms, v[i50], v[i99], v[NR], bad
      }'
}
read -r n1 r1 p50_1 p99_1 max1 bad1 <<<"$(window "$idle1_start" "$pub_start")"
read -r nl rl p50_l p99_l maxl badl <<<"$(window "$pub_start" "$pub_end")"
read -r n2 r2 p50_2 p99_2 max2 bad2 <<<"$(window "$idle2_start" "$idle2_end")"
p99_idle=$(( p99_1 < p99_2 ? p99_1 : p99_2 ))
rebuilds_loaded=$(awk -F, -v a="$pub_start" -v b="$pub_end" 'NR > 1 && $1 >= a && $1 <= b {if (!f) {f = $6}; l = $6} END {print l - f}' "$out/diag.csv")
rebuilds_idle=$(awk -F, -v a1="$idle1_start" -v b1="$pub_start" -v a2="$idle2_start" -v b2="$idle2_end" '
  NR > 1 && $1 >= a1 && $1 < b1 {if (!f1) {f1 = $6}; l1 = $6}
  NR > 1 && $1 >= a2 && $1 < b2 {if (!f2) {f2 = $6}; l2 = $6}
  END {print (l1 - f1) + (l2 - f2)}' "$out/diag.csv")

rss_ref_at=$(( pub_start + RSS_REF * 1000000 ))
rss_ref=$(awk -v t="$rss_ref_at" '$1 >= t {print $2; exit}' "$out/rss.txt")
rss_end=$(awk -v t="$pub_end" '$1 <= t {r = $2} END {print r}' "$out/rss.txt")
node_cpu=$(awk -v a="$pub_start" -v b="$pub_end" -v hz="$(getconf CLK_TCK)" '
  $1 >= a && $1 <= b {if (!t0) {t0 = $1; c0 = $3}; t1 = $1; c1 = $3}
  END {printf "%.0f", (t1 > t0 ? 100 * (c1 - c0) / hz / ((t1 - t0) / 1e6) : 0)}' "$out/rss.txt")
rss_max=$(awk -v a="$pub_start" -v b="$pub_end" '$1 >= a && $1 <= b && $2 > m {m = $2} END {print m}' "$out/rss.txt")

fail=0
verdict() { if [[ "$1" == 1 ]]; then echo PASS; else echo FAIL; fail=1; fi; }
{
  echo "== soak: ${SECONDS_LOAD} s, 2 x ${RATE} outcomes/s, ${QRATE} calls/s ($(date -u +%FT%TZ), node exit code $node_rc, drained: $drained)"
  held=1
  for s in a b; do
    f="$out/pub_$s.txt"
    c=$(committed "soak_$s")
    echo "publisher soak_$s: sent $(kv "$f" sent) (failed $(kv "$f" failed)) in $(kv "$f" seconds) s = $(kv "$f" achieved_rate)/s, most behind schedule $(kv "$f" max_behind); committed $c"
    awk -v a="$(kv "$f" achieved_rate)" -v r="$RATE" 'BEGIN {exit !(a >= 0.99 * r)}' || held=0
  done
  awk -v a="$rl" -v r="$QRATE" 'BEGIN {exit !(a >= 0.99 * r)}' || held=0
  echo "calls idle before: $n1 at ${r1}/s, p50 ${p50_1} us, p99 ${p99_1} us, max ${max1} us, not ok $bad1"
  echo "calls loaded:      $nl at ${rl}/s, p50 ${p50_l} us, p99 ${p99_l} us, max ${maxl} us, not ok $badl; $rebuilds_loaded tree rebuilds"
  echo "calls idle after:  $n2 at ${r2}/s, p50 ${p50_2} us, p99 ${p99_2} us, max ${max2} us, not ok $bad2; rebuilds in idle phases: $rebuilds_idle"
  echo "CPU: node ${node_cpu} % of one core during the load; whole run: $gen_cpu"
  echo "node RSS: ${rss_ref} KiB at ${RSS_REF} s, ${rss_end} KiB at the end, max ${rss_max} KiB"
  ok=1
  for s in a b; do
    f="$out/pub_$s.txt"
    [[ "$(committed "soak_$s")" == "$(kv "$f" sent)" && "$(kv "$f" failed)" == 0 ]] || ok=0
  done
  [[ "$node_rc" == 0 ]] || ok=0
  echo "$(verdict $ok) no outcome lost: sent $(( $(kv "$out/pub_a.txt" sent) + $(kv "$out/pub_b.txt" sent) )), committed $(( $(committed soak_a) + $(committed soak_b) ))"
  ratio=$(awk -v a="$rss_end" -v b="$rss_ref" 'BEGIN {printf "%.3f", a / b}')
  echo "$(verdict "$(awk -v r="$ratio" 'BEGIN {print (r >= 0.9 && r <= 1.1) ? 1 : 0}')") memory flat: RSS end / RSS at ${RSS_REF} s = $ratio (limit 0.9-1.1)"
  lratio=$(awk -v a="$p99_l" -v b="$p99_idle" 'BEGIN {printf "%.3f", (b > 0 ? a / b : 99)}')
  echo "$(verdict "$(awk -v r="$lratio" -v b="$rebuilds_idle" 'BEGIN {print (r <= 1.2 && b == 0) ? 1 : 0}')") latency: p99 loaded / p99 idle = $p99_l / $p99_idle us = $lratio (limit 1.2; idle = the lower of the two idle phases)"
  echo "$(verdict $held) load held: each publisher >= 99 % of ${RATE}/s, calls >= 99 % of ${QRATE}/s during the load"
} | tee "$out/summary.txt"
grep -q FAIL "$out/summary.txt" && exit 1
exit 0
