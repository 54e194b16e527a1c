#!/usr/bin/env bash
# Every endpoint script against one server: clients/curl/run-all.sh [URL]. Runs them all, prints
# each one's line and a count, and exits 1 if any failed. With GRASPD_API_KEY set, auth.sh too.
set -uo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
URL="${1:-http://127.0.0.1:8080}"

scripts=(health plan-raw plan-multipart scene overlay jaws rgbd stereo disparity analyze metrics openapi)
if [ -n "${GRASPD_API_KEY:-}" ]; then
  scripts+=(auth)
fi

passed=0
failed=0
for name in "${scripts[@]}"; do
  if "$HERE/$name.sh" "$URL"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
  fi
done
echo "curl: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
