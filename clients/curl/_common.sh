# shellcheck shell=bash
# Shared by the endpoint scripts (sourced, not run): the base URL, the API key, curl's limits, one
# request helper and the checks, so each NAME.sh reads like the README's curl line it stands for.
#
#   NAME.sh [URL]          URL defaults to http://127.0.0.1:8080
#   GRASPD_API_KEY=KEY     sent as `Authorization: Bearer KEY` when set
#   CURL_MAX_TIME=60       seconds one request may take (connecting: 5 s)
#
# Each script prints one line, `OK   NAME ...` or `FAIL NAME ...`, and exits 1 on failure.

set -euo pipefail

NAME="$(basename "$0" .sh)"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
IMAGES="$REPO/tests/data/images"
BASE_URL="${1:-http://127.0.0.1:8080}"
BASE_URL="${BASE_URL%/}"

WORK="$(mktemp -d "${TMPDIR:-/tmp}/graspd-curl.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

fail() {
  printf 'FAIL %-15s %s\n' "$NAME" "$*"
  exit 1
}

ok() {
  printf 'OK   %-15s %s\n' "$NAME" "$*"
}

command -v curl >/dev/null 2>&1 || fail "curl is not installed"
command -v python3 >/dev/null 2>&1 || fail "python3 is not installed (the JSON checks use it)"
[ -d "$IMAGES" ] || fail "no test images at $IMAGES (run the script from a checkout of the repository)"

# The key goes to curl through a header file, not its command line, so `ps` does not show it.
AUTH=()
if [ -n "${GRASPD_API_KEY:-}" ]; then
  printf 'Authorization: Bearer %s\n' "$GRASPD_API_KEY" >"$WORK/auth-header"
  AUTH=(-H "@$WORK/auth-header")
fi

# call METHOD PATH [curl arguments...]
# Sends one request and sets LABEL, STATUS, CTYPE (media type, lower case, no parameters), BODY
# (file) and HEADERS (file). A request the server does not answer (refused, timed out) fails here.
CALLS=0
call() {
  local method="$1" path="$2"
  shift 2
  CALLS=$((CALLS + 1))
  LABEL="$method $path"
  BODY="$WORK/body-$CALLS"
  HEADERS="$WORK/headers-$CALLS"
  REQUEST_ID="curl-$NAME-$$-$CALLS"
  local out rc=0
  out="$(curl --silent --show-error --connect-timeout 5 --max-time "${CURL_MAX_TIME:-60}" \
    -X "$method" ${AUTH[@]+"${AUTH[@]}"} -H "X-Request-Id: $REQUEST_ID" \
    -o "$BODY" -D "$HEADERS" -w '%{http_code} %{content_type}' \
    "$@" "$BASE_URL$path" 2>"$WORK/curl-stderr")" || rc=$?
  [ "$rc" -eq 0 ] || fail "$LABEL: curl exit $rc: $(tr '\n' ' ' <"$WORK/curl-stderr")"
  STATUS="${out%% *}"
  CTYPE="${out#* }"
  CTYPE="${CTYPE%%;*}"
  CTYPE="$(printf '%s' "$CTYPE" | tr '[:upper:]' '[:lower:]' | tr -d ' ')"
}

# What an error body says, for the failure line: `code: detail` of a problem+json body, else its start.
problem_summary() {
  python3 - "$BODY" <<'PY' 2>/dev/null || head -c 200 "$BODY" | tr '\n' ' '
import json, sys
p = json.load(open(sys.argv[1], encoding="utf-8"))
if not (isinstance(p, dict) and "code" in p):
    sys.exit(1)
print(f"{p['code']}: {p.get('detail')}")
PY
}

expect_status() {
  [ "$STATUS" = "$1" ] || fail "$LABEL: status $STATUS (expected $1), $CTYPE: $(problem_summary)"
}

expect_type() {
  [ "$CTYPE" = "$1" ] || fail "$LABEL: Content-Type $CTYPE (expected $1)"
}

# Every response carries X-Request-Id, and a sane one sent by the client comes back unchanged.
expect_request_id() {
  tr -d '\r' <"$HEADERS" | grep -qix "x-request-id: $REQUEST_ID" ||
    fail "$LABEL: X-Request-Id $REQUEST_ID not echoed ($(grep -i '^x-request-id' "$HEADERS" | tr -d '\r' || echo none))"
}

# expect_png [BIT_DEPTH COLOUR_TYPE]: the PNG signature, then optionally the IHDR's depth and colour
# type (0 grey, 2 RGB, 6 RGBA) at bytes 24 and 25.
expect_png() {
  local signature
  signature="$(head -c 8 "$BODY" | od -An -tx1 | tr -d ' \n')"
  [ "$signature" = "89504e470d0a1a0a" ] || fail "$LABEL: body does not start with the PNG signature ($signature)"
  if [ "$#" -eq 2 ]; then
    local ihdr
    ihdr="$(od -An -tu1 -j24 -N2 "$BODY" | tr -s ' ' | sed 's/^ //; s/ $//')"
    [ "$ihdr" = "$1 $2" ] || fail "$LABEL: PNG bit depth and colour type are '$ihdr' (expected '$1 $2')"
  fi
}

# expect_json "KEY KEY ..." [CONDITION]: the body is a JSON object with these top-level keys, and
# the Python expression CONDITION (over the parsed body `d`) is true.
expect_json() {
  local why
  why="$(python3 - "$BODY" "$1" "${2:-True}" <<'PY' 2>&1
import json, sys
path, keys, condition = sys.argv[1], sys.argv[2].split(), sys.argv[3]
try:
    d = json.load(open(path, encoding="utf-8"))
except ValueError as e:
    sys.exit(f"body is not JSON: {e}")
if not isinstance(d, dict):
    sys.exit(f"body is JSON {type(d).__name__}, not an object")
missing = [k for k in keys if k not in d]
if missing:
    sys.exit(f"missing top-level keys {missing} (has {sorted(d)})")
try:
    # Parenthesised, so a condition may run over several lines.
    held = eval(f"({condition})", {}, {"d": d})
except Exception as e:
    sys.exit(f"check `{' '.join(condition.split())}` raised {type(e).__name__}: {e}")
if not held:
    sys.exit(f"check `{' '.join(condition.split())}` is false")
PY
)" || fail "$LABEL: ${why//$'\n'/ }"
}

# json_value EXPRESSION: a value of the body for the OK line (the body already passed expect_json).
json_value() {
  python3 - "$BODY" "$1" <<'PY'
import json, sys
d = json.load(open(sys.argv[1], encoding="utf-8"))
print(eval(sys.argv[2], {}, {"d": d}))
PY
}
