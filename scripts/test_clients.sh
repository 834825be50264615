#!/usr/bin/env bash
# Tests of the Python client (clients/python) against real `untangle serve` processes:
# builds the daemon (release), pip-installs ./clients/python with pytest and mujoco, runs pytest.
# (The C client's tests are Rust integration tests: `cargo test -p untangle-c`.)
#
#   scripts/test_clients.sh [pytest args...]
#
# The daemon is $UNTANGLE_BIN when set, else target/release/untangle (or, until `serve` is
# wired into src/main.rs, the development entry point examples/untangle_dev).
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-$PWD/target}"

if [[ -z "${UNTANGLE_BIN:-}" ]]; then
    cargo build --release --bin untangle
    UNTANGLE_BIN="$target/release/untangle"
    if ! "$UNTANGLE_BIN" serve --help >/dev/null 2>&1; then
        echo "test_clients: $UNTANGLE_BIN has no serve command yet; using examples/untangle_dev" >&2
        cargo build --release --example untangle_dev
        UNTANGLE_BIN="$target/release/examples/untangle_dev"
    fi
fi
export UNTANGLE_BIN

python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore ./clients/python pytest mujoco
cd clients/python
python3 -m pytest -q tests "$@"
