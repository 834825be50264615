#!/usr/bin/env bash
# The README's test command: every test of the project, on a fresh machine.
# Installs what it needs (Python packages for the independent oracles), builds once in release,
# runs the Rust suites with nextest, then the cross-checks against MeshLab, and ends with one
# summary line "tests: N passed, N failed".
set -uo pipefail
cd "$(dirname "$0")/.."

log() { printf '\n== %s\n' "$*"; }
passed=0
failed=0

log "python packages"
python3 -m pip install -q --disable-pip-version-check -r scripts/requirements-test.txt 2>&1 | grep -v "Running pip as the 'root'" || true

log "build"
cargo build --release --workspace --bins || { echo "tests: 0 passed, 1 failed"; exit 1; }

log "rust tests (nextest)"
if ! command -v cargo-nextest >/dev/null 2>&1; then
    cargo install --locked cargo-nextest >/dev/null 2>&1 || true
fi
out=$(mktemp)
cargo nextest run --release --workspace --no-fail-fast 2>&1 | tee "$out"
summary=$(grep -E "Summary \[" "$out" | tail -n 1)
p=$(echo "$summary" | grep -oE '[0-9]+ passed' | grep -oE '[0-9]+' || echo 0)
f=$(echo "$summary" | grep -oE '[0-9]+ failed' | grep -oE '[0-9]+' || echo 0)
[ -n "$summary" ] || f=1
passed=$((passed + ${p:-0}))
failed=$((failed + ${f:-0}))

run_check() {
    local name=$1
    shift
    log "$name"
    if "$@"; then
        passed=$((passed + 1))
    else
        echo "FAILED: $name"
        failed=$((failed + 1))
    fi
}

if [ -f scripts/meshlab_check.py ]; then
    run_check "MeshLab agrees on intersecting faces" python3 scripts/meshlab_check.py --untangle target/release/untangle --random 40
    run_check "MeshLab agrees on the garment fixtures" python3 scripts/meshlab_check.py --untangle target/release/untangle $(printf -- '--obj %s ' tests/fixtures/garments/*.obj)
fi
if [ -f scripts/meshlib_contours.py ]; then
    run_check "MeshLib agrees on contours, kinds and inside regions" python3 scripts/meshlib_contours.py --untangle target/release/untangle --random 40
fi
if [ -f scripts/meshlab_resolve_check.py ]; then
    run_check "MeshLab finds nothing left after resolve (forces)" python3 scripts/meshlab_resolve_check.py target/release/untangle --mode forces
    run_check "MeshLab finds nothing left after resolve (displace)" python3 scripts/meshlab_resolve_check.py target/release/untangle --mode displace
    run_check "MeshLab finds nothing left after resolve (garments)" python3 scripts/meshlab_resolve_check.py target/release/untangle --mode forces --obj tests/fixtures/garments/polo_front_through_back.obj --obj tests/fixtures/garments/polo_placket_through_back.obj
fi

# The Python client against real daemons (pytest; its closing line is printed above ours).
if [ -f scripts/test_clients.sh ]; then
    log "python client (pytest)"
    pyout=$(mktemp)
    UNTANGLE_BIN="$PWD/target/release/untangle" bash scripts/test_clients.sh 2>&1 | tee "$pyout"
    pp=$(grep -oE '[0-9]+ passed' "$pyout" | tail -n 1 | grep -oE '[0-9]+' || echo 0)
    pf=$(grep -oE '[0-9]+ (failed|error)' "$pyout" | tail -n 1 | grep -oE '[0-9]+' || echo 0)
    [ "${pp:-0}" -gt 0 ] || pf=$((${pf:-0} + 1))
    passed=$((passed + ${pp:-0}))
    failed=$((failed + ${pf:-0}))
fi

# Every unsafe block, fn and impl has a SAFETY comment (text scan, checks itself first).
if [ -f scripts/check_unsafe.sh ]; then
    run_check "every unsafe has a SAFETY comment" bash scripts/check_unsafe.sh
fi
# A bounded cargo-fuzz run of each target (its own instrumented build; FUZZ_SECONDS a target).
if [ -f scripts/fuzz_bounded.sh ]; then
    run_check "bounded fuzzing (cargo-fuzz)" bash scripts/fuzz_bounded.sh
fi

echo
echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
