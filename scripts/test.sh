#!/usr/bin/env bash
# The whole test suite: unit, integration and end-to-end tests (nextest),
# then the documentation examples (nextest does not run doctests).
# Tests that need the shared recordings (../shared/data or $SIANA_DATA_DIR)
# print "SKIPPED …" and pass when the data is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
data="${SIANA_DATA_DIR:-../shared/data}"
if [ ! -d "$data/pyshoe-vicon" ] || [ ! -d "$data/gaitmap-walk" ]; then
  echo "NOTE: the shared recordings were not found at $data (set SIANA_DATA_DIR):"
  echo "      the real-data tests will pass without checking anything (each prints"
  echo "      'SKIPPED …'; see them with: cargo nextest run --no-capture)."
fi
if cargo nextest --version >/dev/null 2>&1; then
  cargo nextest run --workspace --no-fail-fast "$@"
else
  echo "cargo-nextest not found: using cargo test" >&2
  cargo test --workspace --no-fail-fast "$@"
fi
cargo test --workspace --doc
# The HTML report in a real headless browser (installs Debian's chromium if
# missing; prints SKIPPED outside CI when it cannot).
scripts/test_browser.sh
# The Python package (crates/siana-py) and the Dask example: pytest in a venv.
scripts/test_python.sh
