#!/usr/bin/env bash
# A bounded run of every cargo-fuzz target in fuzz/: each target for
# FUZZ_SECONDS (default 20) seconds from its kept corpus (fuzz/corpus/TARGET/), with libFuzzer's
# memory and time limits; fails if any target crashes, panics, breaks an invariant, runs out of
# memory or hangs. New corpus entries go to a scratch directory (the kept corpus stays small);
# a failing input is saved under fuzz/artifacts/TARGET/ and printed with the command that
# replays it.
#
# Works on the stable toolchain: the default build has no sanitizer (`--sanitizer none`; Rust's
# own checks are on: debug assertions, overflow checks, bounds checks). FUZZ_SANITIZER=address
# builds with AddressSanitizer instead, which needs `-Z` flags and so RUSTC_BOOTSTRAP=1 on stable.
#
# Usage: bash scripts/fuzz_bounded.sh [TARGET...]
# Environment: FUZZ_SECONDS (per target), FUZZ_SANITIZER (none|address), FUZZ_TARGET_DIR (the
# instrumented build's target dir, default fuzz/target).
set -uo pipefail
cd "$(dirname "$0")/.."

seconds=${FUZZ_SECONDS:-20}
sanitizer=${FUZZ_SANITIZER:-none}
target_dir=${FUZZ_TARGET_DIR:-$PWD/fuzz/target}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(obj_parse frame_validate analyze_respond)

if ! command -v cargo-fuzz >/dev/null 2>&1; then
    echo "installing cargo-fuzz"
    cargo install --locked cargo-fuzz >/dev/null 2>&1 || { echo "FAILED: cargo install cargo-fuzz"; exit 1; }
fi
if [ "$sanitizer" != none ]; then
    export RUSTC_BOOTSTRAP=1
fi

# clippy-driver compiles the fuzz crate itself (not its dependencies), so the build also runs
# clippy on the targets with fuzz/Cargo.toml's lints (warnings are errors there).
if command -v clippy-driver >/dev/null 2>&1; then
    export RUSTC_WORKSPACE_WRAPPER
    RUSTC_WORKSPACE_WRAPPER=$(command -v clippy-driver)
else
    echo "clippy-driver not found: the fuzz targets are built without clippy's lints"
fi

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
start=$(date +%s)
echo "fuzz build (sanitizer $sanitizer, target dir $target_dir)"
if ! (cd fuzz && cargo fuzz build --sanitizer "$sanitizer" --target-dir "$target_dir") >"$scratch/build.log" 2>&1; then
    tail -n 40 "$scratch/build.log"
    echo "FAILED: fuzz build"
    exit 1
fi
echo "fuzz build took $(($(date +%s) - start)) s"

failed=0
printf '%-16s %10s %8s %9s %8s %s\n' target execs exec/s new_units rss_mb result
for t in "${targets[@]}"; do
    mkdir -p "$scratch/$t" "fuzz/artifacts/$t"
    log="$scratch/$t.log"
    (cd fuzz && cargo fuzz run --sanitizer "$sanitizer" --target-dir "$target_dir" "$t" \
        "$scratch/$t" "corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
        -print_final_stats=1) >"$log" 2>&1
    rc=$?
    stat() { grep -E "^stat::$1:" "$log" | tail -n 1 | awk '{print $2}'; }
    if [ $rc -eq 0 ]; then
        result=ok
    else
        result="FAILED (exit $rc)"
        failed=$((failed + 1))
    fi
    printf '%-16s %10s %8s %9s %8s %s\n' "$t" "$(stat number_of_executed_units)" \
        "$(stat average_exec_per_sec)" "$(stat new_units_added)" "$(stat peak_rss_mb)" "$result"
    if [ $rc -ne 0 ]; then
        grep -E "panicked at|ERROR: libFuzzer|SUMMARY|Test unit written|invariant broken|out-of-memory|timeout" "$log" | head -n 20
        art=$(grep -oE "Test unit written to [^ ]+" "$log" | tail -n 1 | sed 's/Test unit written to //')
        [ -n "$art" ] && echo "replay: (cd fuzz && cargo fuzz run --sanitizer $sanitizer $t $art)"
        tail -n 40 "$log"
    fi
done
echo "fuzzing took $(($(date +%s) - start)) s in all"
[ $failed -eq 0 ]
