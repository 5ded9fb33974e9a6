#!/usr/bin/env bash
# Ingest throughput of the real binary on a generated point-survey log of >= 200 MB
# (issue 2, item 10: target >= 300 MB/s per core). Prints the median of N runs of
# `gyrosurvey ingest LOG -q` (wall clock and user CPU) and MB/s.
#
#   bench/ingest.sh [SIZE_MB=200] [RUNS=5]
#
# The log is written once to ${BENCH_DIR:-/tmp}/gyrosurvey-bench-<SIZE>MB.csv by
# bench/gen_log.py and reused. The file is read once before timing, so the runs measure
# parsing from the page cache, not the disk.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
size_mb="${1:-200}"
runs="${2:-5}"
log="${BENCH_DIR:-/tmp}/gyrosurvey-bench-${size_mb}MB.csv"

cargo build --release --quiet --manifest-path "$root/Cargo.toml"
bin="${CARGO_TARGET_DIR:-$root/target}/release/gyrosurvey"
[ -s "$log" ] || python3 "$here/gen_log.py" -o "$log" --mb "$size_mb"
bytes=$(stat -L -c %s "$log")
cat "$log" > /dev/null

walls=(); users=()
for _ in $(seq "$runs"); do
    out=$( { /usr/bin/time -f "%e %U" "$bin" ingest "$log" -q > /dev/null; } 2>&1 )
    walls+=("${out% *}"); users+=("${out#* }")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
wall=$(median "${walls[@]}"); user=$(median "${users[@]}")
awk -v b="$bytes" -v w="$wall" -v u="$user" -v n="$runs" 'BEGIN {
    printf "ingest %.1f MB, median of %d: %.3f s wall (%.0f MB/s), %.3f s user CPU (%.0f MB/s per core)\n",
        b / 1e6, n, w, b / 1e6 / w, u, (u > 0 ? b / 1e6 / u : 0) }'
