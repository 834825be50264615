#!/usr/bin/env bash
# Tests of the Python client (clients/python) against real `untangle serve` processes: pytest in
# the tests' own virtual environment (target/test-venv, made and filled by scripts/test_venv.sh:
# the client, pytest, MuJoCo), never the system's Python.
# (The C client's tests are Rust integration tests: `cargo test -p untangle-c`.)
#
#   scripts/test_clients.sh [pytest args...]
#
# The daemon is $UNTANGLE_BIN when set, else <target>/release/untangle (<target> is
# $CARGO_TARGET_DIR or ./target), built here with `cargo build --release --bin untangle`.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-$PWD/target}"

if [[ -z "${UNTANGLE_BIN:-}" ]]; then
    cargo build --release --bin untangle
    UNTANGLE_BIN="$target/release/untangle"
fi
if ! "$UNTANGLE_BIN" serve --help >/dev/null 2>&1; then
    echo "test_clients: $UNTANGLE_BIN is not an untangle binary with a serve command" >&2
    exit 1
fi
export UNTANGLE_BIN

python=$(bash scripts/test_venv.sh)
cd clients/python
"$python" -m pytest -q tests "$@"
