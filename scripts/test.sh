#!/usr/bin/env bash
# The README's test command, the full tier: every test of the project, on a fresh machine.
# (The quick tier is `cargo test --workspace`: the Rust tests alone, in debug, no set-up.)
#
# What it installs, and where:
# - Python packages: into a virtual environment of its own, target/test-venv (python3 -m venv;
#   never the system's Python), by scripts/test_venv.sh: the pins of
#   scripts/requirements-test.txt (pymeshlab, meshlib, ipctk, numpy, pytest, mujoco) and the client
#   ./clients/python with its dependencies (iceoryx2). It prints what it installs.
# - cargo-nextest and cargo-fuzz, only when they are not on PATH: `cargo install --locked` puts
#   them in ~/.cargo/bin (cargo's default; $CARGO_HOME/bin when that is set).
#
# What it builds, each cargo profile once: the release profile with the `rerun` feature (the
# live view; nextest's test build, which also builds target/release/untangle, and the
# benchmarks), with clippy-driver as cargo's
# workspace wrapper, so the same build lints the workspace's own crates (every target:
# libraries, binaries, tests, examples, benchmarks); at the end the binary once more without
# the feature (the default build, linted the same way); and the instrumented release build of the
# fuzz targets (fuzz/target, a workspace of its own).
#
# What it runs, each a counted check: `cargo fmt --all --check`; the Rust tests with nextest
# (release, ignored tests included) and the doc tests; the cross-checks against MeshLab and
# MeshLib; the Rerun view read back with rerun-sdk (tests/python); the Python client's tests (scripts/test_clients.sh, pytest, in the venv);
# the lints, as `cargo clippy --workspace --all-targets -- -D warnings` would give them: no
# rustc or clippy warning in the release build of every target (this also enforces a SAFETY
# comment on every unsafe block and a `# Safety` section on every public unsafe fn, the
# workspace's lints); and a bounded fuzzing run (scripts/fuzz_bounded.sh, in the background beside the
# tests; its build runs clippy on the fuzz targets, warnings as errors). It ends with one
# summary line "tests: N passed, N failed".
set -uo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-$PWD/target}"
bin="$target/release/untangle"
start=$(date +%s)

log() { printf '\n== %s (%d s)\n' "$*" $(($(date +%s) - start)); }
passed=0
failed=0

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

log "tools"
for tool in cargo-nextest cargo-fuzz; do
    if command -v "$tool" >/dev/null 2>&1; then
        echo "$tool: $(command -v "$tool")"
    else
        echo "$tool: installing with cargo install --locked into ${CARGO_HOME:-$HOME/.cargo}/bin"
        cargo install --locked "$tool" >/dev/null 2>&1 || echo "FAILED: cargo install $tool"
    fi
done

log "python packages (virtual environment)"
if python=$(bash scripts/test_venv.sh); then
    echo "python: $python"
else
    echo "FAILED: the test venv"
    failed=$((failed + 1))
    python=
fi

run_check "formatting (cargo fmt --all --check)" cargo fmt --all --check

# One release build: nextest's test build also builds the binary the integration tests run,
# target/release/untangle, which the oracles and the Python client then use. (A separate
# `cargo build --release` first would build the workspace's crates twice: the tests unify
# dev-dependency features, e.g. untangle-engine's `test-support`, into them.) clippy-driver
# compiles the workspace's crates in it (lints, then code; dependencies go to rustc as usual),
# so no check build of every dependency is needed for the lints; its warnings are kept and
# counted after the tests (a warning does not stop the tests from running). The exported
# wrapper keeps every later cargo command of this script on the same build.
# Every cargo command of the tests builds the same features: the view is in.
features=(--features untangle/rerun)
lint_log=$(mktemp)
if clippy_driver=$(command -v clippy-driver); then
    export RUSTC_WORKSPACE_WRAPPER=$clippy_driver
    unset CLIPPY_ARGS
else
    echo "clippy-driver not found: the lints run as cargo clippy after the tests"
    clippy_driver=
fi
log "build (release: nextest's test build, linted by clippy-driver)"
if ! cargo nextest run --release --workspace "${features[@]}" --no-run 2> >(tee "$lint_log" >&2) || [ ! -x "$bin" ]; then
    echo "FAILED: the release build (or no $bin)"
    echo "tests: $passed passed, $((failed + 1)) failed"
    exit 1
fi

# The bounded fuzzing run (its own instrumented build, then FUZZ_SECONDS a target) goes on in the
# background from here: the tests below leave a core idle much of the time (processes waiting on
# each other, single-threaded oracles). Its report is printed, and counted, at the end.
log "bounded fuzzing (cargo-fuzz), started in the background"
fuzz_out=$(mktemp)
bash scripts/fuzz_bounded.sh >"$fuzz_out" 2>&1 &
fuzz_pid=$!

# The benchmarks are built (not run) for their lints, beside the fuzz build.
log "build (release: the benchmarks, linted by clippy-driver)"
if ! cargo build --release --workspace "${features[@]}" --benches 2> >(tee -a "$lint_log" >&2); then
    echo "FAILED: the benchmarks' release build"
    failed=$((failed + 1))
fi

log "rust tests (nextest, release)"
out=$(mktemp)
cargo nextest run --release --workspace "${features[@]}" --no-fail-fast --run-ignored all 2>&1 | tee "$out"
summary=$(grep -E "Summary \[" "$out" | tail -n 1)
p=$(echo "$summary" | grep -oE '[0-9]+ passed' | grep -oE '[0-9]+' || echo 0)
f=$(echo "$summary" | grep -oE '[0-9]+ failed' | grep -oE '[0-9]+' || echo 0)
[ -n "$summary" ] || f=1
passed=$((passed + ${p:-0}))
failed=$((failed + ${f:-0}))
rm -f "$out"

# nextest does not run doc tests; cargo does, against the release libraries just built.
run_check "doc tests (cargo test --release --workspace --doc)" \
    cargo test --release --workspace "${features[@]}" --doc

if [ -n "$python" ]; then
    run_check "MeshLab agrees on intersecting faces" "$python" scripts/meshlab_check.py --untangle "$bin" --random 40
    run_check "MeshLab agrees on the garment fixtures" "$python" scripts/meshlab_check.py --untangle "$bin" $(printf -- '--obj %s ' tests/fixtures/garments/*.obj)
    run_check "MeshLib agrees on contours, kinds and inside regions" "$python" scripts/meshlib_contours.py --untangle "$bin" --random 40
    run_check "MeshLab finds nothing left after resolve (forces)" "$python" scripts/meshlab_resolve_check.py "$bin" --mode forces
    run_check "MeshLab finds nothing left after resolve (displace)" "$python" scripts/meshlab_resolve_check.py "$bin" --mode displace
    run_check "MeshLab finds nothing left after resolve (garments)" "$python" scripts/meshlab_resolve_check.py "$bin" --mode forces --obj tests/fixtures/garments/polo_front_through_back.obj --obj tests/fixtures/garments/polo_placket_through_back.obj --obj tests/fixtures/garments/tshirt_collapsed.obj --obj tests/fixtures/garments/polo_collapsed.obj
    run_check "ipctk: resolve --thickness leaves no intersection and keeps H" "$python" scripts/ipctk_check.py --untangle "$bin" --obj tests/fixtures/garments/polo_front_through_back.obj:0.1

    run_check "Rerun view: recordings read back with rerun-sdk (pytest tests/python)" \
        env UNTANGLE_BIN="$bin" "$python" -m pytest -q tests/python

    # The Python client against real daemons (pytest; its closing line is printed above ours).
    log "python client (pytest)"
    pyout=$(mktemp)
    UNTANGLE_BIN="$bin" bash scripts/test_clients.sh 2>&1 | tee "$pyout"
    pp=$(grep -oE '[0-9]+ passed' "$pyout" | tail -n 1 | grep -oE '[0-9]+' || echo 0)
    pf=$(grep -oE '[0-9]+ (failed|error)' "$pyout" | tail -n 1 | grep -oE '[0-9]+' || echo 0)
    [ "${pp:-0}" -gt 0 ] || pf=$((${pf:-0} + 1))
    passed=$((passed + ${pp:-0}))
    failed=$((failed + ${pf:-0}))
    rm -f "$pyout"
fi

# A warning of rustc or clippy in any of the workspace's crates, as cargo printed it in the build
# above (cargo replays a fresh crate's warnings, so a build with nothing to do still shows them).
lints_clean() {
    local found
    found=$(grep -E '^(warning|error)(\[[A-Za-z0-9_:-]+\])?: ' "$lint_log" |
        grep -vE '^warning: `[^`]+` \([^)]*\) generated [0-9]+ warnings?' || true)
    if [ -n "$found" ]; then
        echo "$found"
        return 1
    fi
}
# The default build, without the view: it must build, and lint, on its own (this also leaves the
# binary the README's demo builds in place).
log "build (release: the default binary, without the view, linted by clippy-driver)"
if ! cargo build --release --bin untangle 2> >(tee -a "$lint_log" >&2); then
    echo "FAILED: the default release build"
    failed=$((failed + 1))
fi
if [ -n "$clippy_driver" ]; then
    run_check "lints (clippy-driver in the release build of every target, no warning)" lints_clean
else
    run_check "lints (cargo clippy --workspace --all-targets -- -D warnings)" \
        cargo clippy --workspace --all-targets -- -D warnings
fi
rm -f "$lint_log"
log "bounded fuzzing (cargo-fuzz): waiting for it"
if wait "$fuzz_pid"; then
    cat "$fuzz_out"
    passed=$((passed + 1))
else
    cat "$fuzz_out"
    echo "FAILED: bounded fuzzing (cargo-fuzz)"
    failed=$((failed + 1))
fi
rm -f "$fuzz_out"

echo
echo "test.sh took $(($(date +%s) - start)) s"
echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
