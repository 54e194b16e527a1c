#!/usr/bin/env bash
# schemathesis against the served /openapi.json of the release server: no 5xx, and every answer's
# status, content type, headers and body as the document says.
#
# Run from anywhere after `cargo build --release --locked`:  tests/schemathesis/run.sh
# Environment: GRASPD_BIN (default ./target/release/graspd), SCHEMATHESIS_MAX_EXAMPLES (default
# 50 per operation), SCHEMATHESIS_SEED (default fixed, so CI runs are reproducible; `random` for a
# new one), SCHEMATHESIS_VENV (default target/schemathesis-venv).
set -euo pipefail
cd "$(dirname "$0")/../.."

SCHEMATHESIS_VERSION="4.32.5"
BIN="${GRASPD_BIN:-./target/release/graspd}"
MAX_EXAMPLES="${SCHEMATHESIS_MAX_EXAMPLES:-50}"
SEED="${SCHEMATHESIS_SEED:-20261212}"
VENV="${SCHEMATHESIS_VENV:-target/schemathesis-venv}"

if [ ! -x "$BIN" ]; then
  echo "no server binary at $BIN: run \`cargo build --release --locked\` first (or set GRASPD_BIN)" >&2
  exit 1
fi

if [ ! -x "$VENV/bin/schemathesis" ] || ! "$VENV/bin/schemathesis" --version | grep -q "$SCHEMATHESIS_VERSION"; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check "schemathesis==$SCHEMATHESIS_VERSION"
fi

work="$(mktemp -d)"
log="$work/server.log"
# The server's own settings only: no GRASPD_* from the caller's environment. The subshell execs
# the server, so $! is the server's pid.
(
  for name in $(compgen -e); do
    case "$name" in GRASPD_*) unset "$name" ;; esac
  done
  exec "$BIN" serve --bind 127.0.0.1:0 --log-format json
) 2>"$log" &
pid=$!
# shellcheck disable=SC2317  # called by the EXIT trap
stop_server() {
  kill -TERM "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  rm -rf "$work"
}
trap stop_server EXIT

# The port is the one the server logs it bound (port 0: no race for a free port); then /healthz.
addr=""
for _ in $(seq 1 100); do
  addr="$(grep -o '"addr":"[^"]*"' "$log" 2>/dev/null | head -n 1 | cut -d'"' -f4 || true)"
  [ -n "$addr" ] && break
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "the server exited before listening:" >&2
    cat "$log" >&2
    exit 1
  fi
  sleep 0.1
done
if [ -z "$addr" ]; then
  echo "the server did not log its address within 10 s" >&2
  exit 1
fi
healthy=""
for _ in $(seq 1 100); do
  if python3 -c "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://$addr/healthz', timeout=1).status != 200)" 2>/dev/null; then
    healthy=yes
    break
  fi
  sleep 0.1
done
if [ -z "$healthy" ]; then
  echo "http://$addr/healthz did not answer 200 within 10 s" >&2
  exit 1
fi
echo "graspd at http://$addr (pid $pid); schemathesis $SCHEMATHESIS_VERSION, $MAX_EXAMPLES examples per operation, seed $SEED"

seed_option=(--seed "$SEED")
[ "$SEED" = "random" ] && seed_option=()

# Every check but positive_data_acceptance: a request can fit the schema and still be refused for
# what a schema cannot say (bytes that are not an image, a mask of another size, a calibration that
# is not rectified, a query parameter's range), and those refusals are the point of the 4xx table.
# schemathesis keeps a cache in its working directory: give it one under target/.
root="$(pwd)"
schemathesis_bin="$(cd "$VENV/bin" && pwd)/schemathesis"
mkdir -p target/schemathesis
run_schemathesis() {
  (cd target/schemathesis && SCHEMATHESIS_HOOKS=hooks PYTHONPATH="$root/tests/schemathesis${PYTHONPATH:+:$PYTHONPATH}" \
    "$schemathesis_bin" run "http://$addr/openapi.json" \
    --checks all --exclude-checks positive_data_acceptance \
    --max-examples "$MAX_EXAMPLES" "${seed_option[@]}" \
    --workers 1 --request-timeout 60 --max-failures 20 --generation-database none \
    --suppress-health-check too_slow,filter_too_much \
    --report junit --report-dir report) 2>&1 | tee "$work/schemathesis.out"
  return "${PIPESTATUS[0]}"
}
status=0
run_schemathesis || status=$?
# Hypothesis, inside schemathesis, describes its filter lambdas with ast.parse, and CPython 3.11's
# AST constructor keeps its recursion depth per interpreter, not per thread (python/cpython
# gh-106905): two workers parsing at once fail with "AST constructor recursion depth mismatch", a
# Runtime Error of the tool with no request sent and no check failed (CI at 6ba5ef1 once, at
# 93c5871 twice running). Hence one worker (8 s here against 7 with two). Should that error still
# come, it alone, and only once, is run again; any failed check or other error stands.
if [ "$status" -ne 0 ] && grep -q "AST constructor recursion depth mismatch" "$work/schemathesis.out" \
  && ! grep -q "= FAILURES =" "$work/schemathesis.out"; then
  echo "schemathesis hit hypothesis's lambda-description error (a tool error, no check failed): running it once more"
  status=0
  run_schemathesis || status=$?
fi

# What the server answered, by route and status, from its one log line per request.
python3 - "$log" <<'PY'
import collections, json, sys
counts = collections.Counter()
for line in open(sys.argv[1], encoding="utf-8", errors="replace"):
    try:
        entry = json.loads(line)
    except ValueError:
        continue
    fields = entry.get("fields", entry)
    if "status" in fields and "route" in fields:
        counts[(fields["route"], fields["status"], fields.get("code", "-"))] += 1
print("server answers by route, status and code:")
for (route, status, code), n in sorted(counts.items()):
    print(f"  {route:<18} {status} {code:<24} {n}")
PY

if ! kill -0 "$pid" 2>/dev/null; then
  echo "the server died during the run:" >&2
  tail -n 50 "$log" >&2
  exit 1
fi
if grep -q '"level":"ERROR"' "$log"; then
  echo "the server logged errors during the run:" >&2
  grep '"level":"ERROR"' "$log" | head -n 20 >&2
  status=1
fi
exit "$status"
