#!/usr/bin/env bash
# The service's own cost in instructions: callgrind counts (user space, deterministic) per request
# of the release server against per plan of the library, on the load test's input, for the full
# database and for max_valid=0, with 1 and with 16 concurrent clients. Wall-clock and CPU figures
# on a shared 2-core VM drift by 10-30 % within a minute; instruction counts do not, so this is the
# overhead figure that can be compared between runs. Kernel work (socket copies, page faults) is
# not counted.
#
# Needs valgrind (Debian: apt-get install valgrind) and curl. Usage: bash tests/benches/instructions.sh
# Each count is the difference between two runs (LOW and HIGH plans or requests) over HIGH - LOW,
# so start-up and shutdown cancel. Takes about 10 minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v valgrind >/dev/null || { echo "valgrind is needed (apt-get install valgrind)" >&2; exit 1; }
LOW=${LOW:-4}
HIGH=${HIGH:-20}
PORT=${PORT:-8097}
target=${CARGO_TARGET_DIR:-target}
cargo build --quiet --release --locked -p graspd --bin graspd
cargo bench --quiet --locked --bench plan_instructions --no-run 2>/dev/null
lib_bin=$(ls -t "$target"/release/deps/plan_instructions-* | grep -v '\.d$' | head -1)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
png="$work/hammer640.png"
PLAN_PNG_OUT="$png" "$lib_bin" >/dev/null
# Only one rayon thread on both sides: callgrind runs threads one at a time, and idle workers'
# spinning would otherwise add noise to the counts.
export RAYON_NUM_THREADS=1

refs() { grep -o 'refs: *[0-9,]*' "$1" | tr -dc '0-9'; }

library() { # count env...
  local count=$1; shift
  env PLAN_COUNT="$count" "$@" valgrind --tool=callgrind --callgrind-out-file=/dev/null "$lib_bin" >"$work/lib.log" 2>&1
  refs "$work/lib.log"
}

server() { # requests clients query
  local n=$1 clients=$2 query=$3
  GRASPD_MAX_QUEUED_PLANS=64 GRASPD_REQUEST_TIMEOUT_MS=600000 GRASPD_QUEUE_TIMEOUT_MS=600000 \
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$target/release/graspd" serve \
    --bind "127.0.0.1:$PORT" --log-format json >"$work/srv.log" 2>&1 &
  local pid=$!
  for _ in $(seq 1 240); do curl -s -o /dev/null "http://127.0.0.1:$PORT/healthz" && break; sleep 0.5; done
  seq 1 "$n" | xargs -P "$clients" -I{} curl -s -o /dev/null -w '%{http_code}\n' \
    -H 'content-type: image/png' --data-binary "@$png" "http://127.0.0.1:$PORT/v1/plan$query" >"$work/codes"
  kill -TERM "$pid"; wait "$pid" || true
  if grep -qv '^200$' "$work/codes"; then echo "a request failed: $(sort "$work/codes" | uniq -c)" >&2; exit 1; fi
  refs "$work/srv.log"
}

per() { echo $(( ($2 - $1) / (HIGH - LOW) )); }
pct() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%+.1f %%", (a / b - 1) * 100 }'; }

echo "| answer | clients | server instr/request | library instr/plan | overhead (HTTP + JSON) | library + JSON | overhead (HTTP alone) |"
echo "|---|---|---|---|---|---|---|"
for form in full compact; do
  if [ "$form" = compact ]; then query='?max_valid=0'; flag=(PLAN_COMPACT=1); else query=''; flag=(); fi
  plan=$(per "$(library "$LOW" "${flag[@]}")" "$(library "$HIGH" "${flag[@]}")")
  plan_json=$(per "$(library "$LOW" "${flag[@]}" PLAN_JSON=1)" "$(library "$HIGH" "${flag[@]}" PLAN_JSON=1)")
  for clients in 1 16; do
    request=$(per "$(server "$LOW" "$clients" "$query")" "$(server "$HIGH" "$clients" "$query")")
    echo "| $form | $clients | $request | $plan | $(pct "$request" "$plan") | $plan_json | $(pct "$request" "$plan_json") |"
  done
done
