#!/usr/bin/env bash
# The console's browser tests: a fresh virtual environment under target/ with Playwright, pytest and
# Pillow from PyPI, then pytest driving the system's headless Chromium (Debian's `chromium`; never a
# browser Playwright downloads) against the release server. Run from anywhere after
# `cargo build --release --locked`. GRASPD_BIN names the server (default target/release/graspd),
# CHROMIUM the browser (default /usr/bin/chromium); GRASPD_CONSOLE_SCREENSHOTS=docs also writes the
# README's screenshots (docs/console-*.png). Extra arguments go to pytest.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
# The screenshots' folder as given from the caller's folder, before this script moves.
if [ -n "${GRASPD_CONSOLE_SCREENSHOTS:-}" ]; then
  mkdir -p "$GRASPD_CONSOLE_SCREENSHOTS"
  GRASPD_CONSOLE_SCREENSHOTS="$(cd "$GRASPD_CONSOLE_SCREENSHOTS" && pwd)"
  export GRASPD_CONSOLE_SCREENSHOTS
fi
cd "$ROOT"

PYTHON="${PYTHON:-python3}"
VENV="$ROOT/target/browser-tests-venv"
export GRASPD_BIN="${GRASPD_BIN:-$ROOT/target/release/graspd}"
export CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
# Playwright must not look for (or fetch) browsers of its own.
export PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1
if [ ! -x "$GRASPD_BIN" ]; then
  echo "tests/browser/ci.sh: no server binary at $GRASPD_BIN (run cargo build --release --locked first)" >&2
  exit 1
fi
if [ ! -x "$CHROMIUM" ]; then
  echo "tests/browser/ci.sh: no Chromium at $CHROMIUM (apt-get install chromium)" >&2
  exit 1
fi

echo "== browser tests: venv at $VENV ($("$PYTHON" --version)), $("$CHROMIUM" --version 2>/dev/null)"
"$PYTHON" -m venv --clear "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/browser/requirements.txt

echo "== browser tests: pytest tests/browser against $GRASPD_BIN"
cd tests/browser
PYTHONDONTWRITEBYTECODE=1 "$VENV/bin/python" -m pytest -p no:cacheprovider . "$@"
