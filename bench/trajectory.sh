#!/usr/bin/env bash
# Trajectory end to end (issue 2 item 10): a generated 10^6-station file through
# `gyrosurvey trajectory --format csv -o FILE`, CSV in and CSV out; target under 0.5 s.
# Prints the median wall time (hyperfine if installed, else repeated /usr/bin/time).
#
# usage (from anywhere): bench/trajectory.sh [STATIONS] [RUNS]
set -euo pipefail
n=${1:-1000000}
runs=${2:-10}
root=$(cd "$(dirname "$0")/.." && pwd)
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
bin="${CARGO_TARGET_DIR:-$root/target}/release/gyrosurvey"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
input="$work/well.stations.csv"
output="$work/well.trajectory.csv"
python3 "$root/bench/gen_stations.py" "$n" "$input"
echo "input: $n stations, $(du -h "$input" | cut -f1); $(nproc) cores"
cmd="$bin trajectory $input --format csv -o $output"
if command -v hyperfine >/dev/null; then
    hyperfine --warmup 2 --runs "$runs" --export-json "$work/times.json" "$cmd"
    python3 - "$work/times.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"][0]
print(f"median {r['median']:.3f} s (min {r['min']:.3f}, max {r['max']:.3f}, {len(r['times'])} runs)")
PY
else
    $cmd  # warm the page cache
    for _ in $(seq "$runs"); do
        /usr/bin/time -f "%e" $cmd 2>&1 >/dev/null | tail -1
    done | sort -n | awk '{t[NR] = $1} END {m = (NR % 2) ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2; printf "median %.3f s (%d runs, /usr/bin/time)\n", m, NR}'
fi
echo "output: $(wc -l < "$output") lines, $(du -h "$output" | cut -f1)"
