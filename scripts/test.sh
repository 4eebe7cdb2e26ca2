#!/usr/bin/env bash
# The test command: sets up .venv (fontTools and the OpenType Sanitizer, pinned in
# tests/requirements.txt) when it is missing or stale, then runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
req=tests/requirements.txt
if [ ! -x .venv/bin/python ] || ! cmp -s "$req" .venv/requirements.txt; then
  rm -rf .venv
  python3 -m venv .venv
  .venv/bin/pip install --quiet --disable-pip-version-check -r "$req"
  cp "$req" .venv/requirements.txt
fi
export ZIMORPH_PYTHON="$PWD/.venv/bin/python"
exec cargo test --release "$@"
