#!/usr/bin/env bash
# The Python client's CI: a fresh virtual environment under target/, the package installed from
# clients/python with its test and type-check extras (from PyPI), `mypy --strict` on its sources, and
# pytest against the real release server. Run from anywhere after `cargo build --release --locked`;
# GRASPD_BIN names the server binary (default: target/release/graspd of this repository).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"

PYTHON="${PYTHON:-python3}"
VENV="$ROOT/target/python-client-venv"
export GRASPD_BIN="${GRASPD_BIN:-$ROOT/target/release/graspd}"
if [ ! -x "$GRASPD_BIN" ]; then
  echo "clients/python/ci.sh: no server binary at $GRASPD_BIN (run cargo build --release --locked first)" >&2
  exit 1
fi

echo "== python client: venv at $VENV ($("$PYTHON" --version))"
"$PYTHON" -m venv --clear "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "$ROOT/clients/python[test,typecheck]"

echo "== python client: mypy --strict clients/python/src clients/python/tests/typing_check.py"
# typing_check.py: the methods both clients share still type as each client's own.
"$VENV/bin/python" -m mypy --strict --cache-dir "$VENV/mypy-cache" clients/python/src \
  clients/python/tests/typing_check.py

echo "== python client: pytest against $GRASPD_BIN"
# No caches or bytecode in the source tree; the tests import the installed package.
PYTHONDONTWRITEBYTECODE=1 "$VENV/bin/python" -m pytest -p no:cacheprovider clients/python/tests "$@"
