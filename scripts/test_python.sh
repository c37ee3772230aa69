#!/usr/bin/env bash
# The Python package's tests: a venv under target/, the pinned tools
# (crates/siana-py/requirements-test.txt), `pip install ./crates/siana-py`
# (maturin builds the extension), then pytest (crates/siana-py/tests),
# which also runs examples/dask_cluster.py on a local Dask cluster.
# Without a reachable package index this prints SKIPPED and exits 0,
# except under CI=true, where it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
venv="${SIANA_PY_VENV:-target/python-venv}"
req=crates/siana-py/requirements-test.txt

skip_or_fail() {
  if [ "${CI:-}" = "true" ]; then
    echo "python tests FAILED: $1" >&2
    exit 1
  fi
  echo "python tests SKIPPED: $1 (CI=true makes this an error)"
  exit 0
}

command -v python3 >/dev/null || skip_or_fail "python3 not found"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv" || skip_or_fail "python3 -m venv failed (Debian: apt-get install python3-venv)"
fi
py="$venv/bin/python"
# The build backend runs the venv's maturin and pytest finds the venv's tools.
export PATH="$PWD/$venv/bin:$PATH"
# Re-install only when the pins changed (a stamp beside the venv).
if ! cmp -s "$req" "$venv/requirements.stamp"; then
  if ! "$py" -m pip install -q --disable-pip-version-check --timeout 30 --retries 2 -r "$req"; then
    skip_or_fail "pip could not install $req (no package index reachable?)"
  fi
  cp "$req" "$venv/requirements.stamp"
fi

# The package as a user installs it (no build isolation: maturin is pinned above).
"$py" -m pip install -q --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps ./crates/siana-py
# The CLI the equality tests compare against: the binary scripts/test.sh's
# test run builds (the same `cargo test --workspace` selection and profile,
# so after that run this compiles nothing).
cargo test -q --workspace --no-run
export SIANA_BIN="$PWD/target/debug/siana"
echo "python package built and installed ($(( $(date +%s) - start )) s)"
# -rs: name every skipped test and why (the shared-data ones without the data).
"$py" -m pytest -q -rs crates/siana-py/tests "$@"
echo "python tests: $(( $(date +%s) - start )) s"
