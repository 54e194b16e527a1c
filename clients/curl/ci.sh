#!/usr/bin/env bash
# CI for the curl scripts, from the repository root after `cargo build --release --locked`:
#   clients/curl/ci.sh            (GRASPD_BIN=path/to/graspd to test another binary)
# 1. a server without keys on a free loopback port: run-all.sh must pass;
# 2. a server with two API keys (GRASPD_API_KEYS): run-all.sh with one key must pass (auth.sh
#    included: no key and a wrong key get 401), a script without the key must FAIL, and the
#    metrics must count the request under the key's cell.
# Both servers get SIGTERM at the end and must exit 0. The Middlebury pair in
# ../shared/data/stereo_middeval3_q/Adirondack, when present, also goes through stereo and disparity.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
CURL_DIR="clients/curl"
BIN="${GRASPD_BIN:-./target/release/graspd}"
[ -x "$BIN" ] || {
  echo "clients/curl/ci.sh: no server binary at $BIN (cargo build --release --locked, or set GRASPD_BIN)" >&2
  exit 1
}

TMP="$(mktemp -d "${TMPDIR:-/tmp}/graspd-curl-ci.XXXXXX")"
PIDS=()
cleanup() {
  local pid
  for pid in ${PIDS[@]+"${PIDS[@]}"}; do
    kill "$pid" 2>/dev/null || true
  done
  for pid in ${PIDS[@]+"${PIDS[@]}"}; do
    wait "$pid" 2>/dev/null || true
  done
  rm -rf "$TMP"
}
trap cleanup EXIT

# The server refuses to start on any GRASPD_* variable it does not know, and this shell may carry
# client-side ones (GRASPD_API_KEY, GRASPD_BIN): start it with none of them.
server_env=(env)
while read -r name; do
  server_env+=(-u "$name")
done < <(compgen -e | grep '^GRASPD_' || true)

# start_server NAME [VAR=VALUE...]: starts graspd on 127.0.0.1:0 and sets URL from the address it
# logs, then waits (bounded) for /healthz to answer 200. Sets PID.
start_server() {
  local name="$1" log="$TMP/$1.log" addr="" i
  shift
  "${server_env[@]}" "$@" "$BIN" serve --bind 127.0.0.1:0 --log-format text >"$log" 2>&1 &
  PID=$!
  PIDS+=("$PID")
  for i in $(seq 1 100); do
    addr="$(grep -o 'listening on http://[0-9.]*:[0-9]*' "$log" | head -n 1 | sed 's#.*http://##' || true)"
    [ -n "$addr" ] && break
    kill -0 "$PID" 2>/dev/null || break
    sleep 0.1
  done
  if [ -z "$addr" ]; then
    echo "FAIL ci: server $name did not start (after ${i}x0.1 s); its log:" >&2
    cat "$log" >&2
    exit 1
  fi
  URL="http://$addr"
  for i in $(seq 1 50); do
    if [ "$(curl -s -o /dev/null -w '%{http_code}' --max-time 2 "$URL/healthz" || true)" = 200 ]; then
      echo "== server $name on $URL (pid $PID)"
      return 0
    fi
    sleep 0.1
  done
  echo "FAIL ci: server $name at $URL never answered /healthz with 200; its log:" >&2
  cat "$log" >&2
  exit 1
}

# stop_server PID NAME: SIGTERM, then it must exit 0 within 10 s (README: "the process exits 0").
stop_server() {
  local pid="$1" name="$2" i rc=0
  kill -TERM "$pid"
  for i in $(seq 1 100); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    echo "FAIL ci: server $name still running 10 s after SIGTERM" >&2
    return 1
  fi
  wait "$pid" || rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "FAIL ci: server $name exited $rc after SIGTERM; its log:" >&2
    tail -n 20 "$TMP/$name.log" >&2
    return 1
  fi
  echo "OK   ci              server $name exited 0 on SIGTERM"
}

result=0
STEREO_PAIR="../shared/data/stereo_middeval3_q/Adirondack"

# 1. No keys.
start_server open
OPEN_PID="$PID" OPEN_URL="$URL"
env -u GRASPD_API_KEY "$CURL_DIR/run-all.sh" "$OPEN_URL" || result=1
if [ -f "$STEREO_PAIR/im0.png" ]; then
  echo "== the Middlebury pair $STEREO_PAIR"
  STEREO_DIR="$STEREO_PAIR" "$CURL_DIR/stereo.sh" "$OPEN_URL" || result=1
  STEREO_DIR="$STEREO_PAIR" "$CURL_DIR/disparity.sh" "$OPEN_URL" || result=1
else
  echo "== no $STEREO_PAIR here (optional data): stereo ran on the rendered stereo table only"
fi

# 2. Two cells with keys made for this run.
KEY_A="ci-a-$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')"
KEY_B="ci-b-$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')"
start_server keyed "GRASPD_API_KEYS=ci-cell-a:$KEY_A,ci-cell-b:$KEY_B"
KEYED_PID="$PID" KEYED_URL="$URL"
GRASPD_API_KEY="$KEY_A" "$CURL_DIR/run-all.sh" "$KEYED_URL" || result=1
# Without the key the same script must fail, and say why.
if out="$(env -u GRASPD_API_KEY "$CURL_DIR/plan-raw.sh" "$KEYED_URL")"; then
  echo "FAIL ci              plan-raw.sh without a key passed against a server with keys: $out"
  result=1
elif [[ "$out" == *"status 401"*"unauthorized"* ]]; then
  echo "OK   ci              plan-raw.sh without a key fails with 401 unauthorized"
else
  echo "FAIL ci              plan-raw.sh without a key failed, but not with 401: $out"
  result=1
fi
# The second key works too, and each cell's plans are counted under its own name.
GRASPD_API_KEY="$KEY_B" "$CURL_DIR/analyze.sh" "$KEYED_URL" || result=1
metrics="$(curl -s --max-time 10 "$KEYED_URL/metrics")"
for cell in ci-cell-a ci-cell-b; do
  if grep -q "^graspd_http_requests_total{.*status=\"200\",cell=\"$cell\"}" <<<"$metrics"; then
    echo "OK   ci              /metrics counts 200s of cell $cell"
  else
    echo "FAIL ci              /metrics has no 200 of cell $cell"
    result=1
  fi
done
# The keys never reach the logs.
if grep -qF -e "$KEY_A" -e "$KEY_B" "$TMP/keyed.log"; then
  echo "FAIL ci              an API key appears in the server's log"
  result=1
fi

stop_server "$OPEN_PID" open || result=1
stop_server "$KEYED_PID" keyed || result=1
PIDS=()

if [ "$result" -eq 0 ]; then
  echo "== clients/curl/ci.sh: every check passed"
else
  echo "== clients/curl/ci.sh: FAILED (lines starting with FAIL above)"
fi
exit "$result"
