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
# The stroke data the templates are built from, for the test that rebuilds them.
data=target/hanzi-writer-data
if [ ! -f "$data/node_modules/hanzi-writer-data/package.json" ]; then
  mkdir -p "$data"
  npm install --silent --no-audit --no-fund --prefix "$data" hanzi-writer-data@2.0.1 >/dev/null
fi
export ZIMORPH_HANZI_DATA="$PWD/$data/node_modules/hanzi-writer-data"
# The release profile's cross-crate optimisation would be redone for every test binary.
exec cargo test --profile fast-build "$@"
