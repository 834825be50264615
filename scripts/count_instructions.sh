#!/usr/bin/env bash
# Instructions a frame of the analysis of the 100k tangled sheet, counted by callgrind (repeatable
# on a shared machine, unlike wall time), one thread:
#
#     bash scripts/count_instructions.sh [SIZE] [FRAMES]
#     bash scripts/count_instructions.sh MESH.obj [FRAMES]     # a file instead (a garment)
#
# Rows: full (`Analyzer::run_full`, every pair retested), incremental with a 5% patch moving, and
# drift (every vertex moves ~1% of an edge a frame). Each figure is the difference between a run
# of FRAMES + 1 frames and one of 1 frame, divided by FRAMES, minus the same for the motion alone:
# a mean over the frames, the frames where vertices leave their boxes included.
set -euo pipefail
size=${1:-224}
if [[ "$size" == *.obj ]]; then size=$(realpath "$size"); fi
cd "$(dirname "$0")/.."
frames=${2:-40}
cargo build --release --example analyze_timing --bin untangle -q
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ "$size" == *.obj ]]; then
    cp "$size" "$tmp/sheet.obj"
    name=$(basename "$size")
else
    ./target/release/untangle scene tangled_sheet --size "$size" -o "$tmp/sheet.obj" >/dev/null
    name="tangled_sheet size $size"
fi
count() {
    RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
        ./target/release/examples/analyze_timing "$tmp/sheet.obj" "$@" 2>&1 \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
per_frame() { # args: mode flags
    local a b ma mb
    a=$(count 1 "$@"); b=$(count $((frames + 1)) "$@")
    if [ "$1" = "--full" ]; then ma=0; mb=0; else
        ma=$(count 1 "$@" --motion-only); mb=$(count $((frames + 1)) "$@" --motion-only)
    fi
    echo $(( (b - a - (mb - ma)) / frames ))
}
full=$(per_frame --full)
inc=$(per_frame --incremental)
drift=$(per_frame --drift)
awk -v s="$name" -v f="$full" -v i="$inc" -v d="$drift" 'BEGIN {
    printf "| %s | instructions a frame | of full |\n|---|---|---|\n", s
    printf "| full | %.1f M | 100%% |\n", f / 1e6
    printf "| incremental, 5%% patch | %.1f M | %.0f%% |\n", i / 1e6, 100 * i / f
    printf "| drift, every vertex | %.1f M | %.0f%% |\n", d / 1e6, 100 * d / f
}'
