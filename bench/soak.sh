#!/usr/bin/env bash
# Large-log soak (issue #8 item 3): a generated raw log of ${SOAK_MB:-2000} MB (2 GB) through
# `gyrosurvey ingest` and `gyrosurvey survey`, each under `/usr/bin/time -v`, with the resident
# set sampled every 0.2 s from /proc so "flat" is seen, not assumed. Prints, per command: wall
# time, throughput (MB/s of log), CPU, peak RSS (time -v) and the sampled RSS after the first
# second (min / median / max). Run on demand, not in CI; BENCHMARKS.md records a run.
#
#   bench/soak.sh                 # 2000 MB (about 4 min to generate, once; reused afterwards)
#   SOAK_MB=200 bench/soak.sh     # a smaller file
#
# The log is written once to ${SOAK_DIR:-/tmp}/gyrosurvey-soak-<MB>MB.csv by bench/gen_log.py
# (a point survey at 100 Hz, 40 s a position, stations every 30 m) and read once before timing,
# so the runs measure the program, not the disk. Outputs go to a temporary directory.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
mb="${SOAK_MB:-2000}"
log="${SOAK_DIR:-/tmp}/gyrosurvey-soak-${mb}MB.csv"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

cargo build --release --quiet --manifest-path "$root/Cargo.toml"
bin="${CARGO_TARGET_DIR:-$root/target}/release/gyrosurvey"
if [ ! -s "$log" ]; then
    python3 "$here/gen_log.py" -o "$log.part" --mb "$mb"
    mv "$log.part" "$log"
fi
bytes=$(stat -L -c %s "$log")
cat "$log" > /dev/null
echo "log: $log, $((bytes / 1000000)) MB, $(grep -c '' "$log") lines; $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)"

soak() { # name, args...: one run under time -v with the RSS sampled
    local name=$1; shift
    /usr/bin/time -v -o "$out/$name.time" "$bin" "$@" > "$out/$name.stdout" &
    local tpid=$! pid=""
    while [ -z "$pid" ] && kill -0 "$tpid" 2>/dev/null; do pid=$(pgrep -P "$tpid" || true); sleep 0.01; done
    : > "$out/$name.rss"
    local t=0
    while [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; do
        awk -v t="$t" '/^VmRSS/ {print t, $2}' "/proc/$pid/status" 2>/dev/null >> "$out/$name.rss" || true
        sleep 0.2; t=$((t + 1))
    done
    wait "$tpid"
    local wall user sys peak
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s}' "$out/$name.time")
    user=$(awk -F': ' '/User time/ {print $2}' "$out/$name.time")
    sys=$(awk -F': ' '/System time/ {print $2}' "$out/$name.time")
    peak=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$out/$name.time")
    sort -n -k2 "$out/$name.rss" | awk -v n="$name" -v b="$bytes" -v w="$wall" -v u="$user" -v s="$sys" -v p="$peak" '
        $1 >= 5 {r[++k] = $2}
        END {
            printf "%s: %.2f s wall, %.0f MB/s, CPU %.2f s user + %.2f s sys, peak RSS %.1f MiB", n, w, b / 1e6 / w, u, s, p / 1024
            if (k) printf "; sampled RSS after 1 s: min %.1f / median %.1f / max %.1f MiB over %d samples", r[1] / 1024, r[int((k + 1) / 2)] / 1024, r[k] / 1024, k
            printf "\n"
        }'
}

soak ingest ingest "$log" -q -o "$out/positions.csv"
soak survey survey "$log" --format csv -q -o "$out/survey.csv"
echo "ingest: $(grep -vc '^#' "$out/positions.csv") position lines; survey: $(($(grep -c '' "$out/survey.csv") - 1)) stations," \
     "QC flags: $(awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "qc") c = i} NR > 1 && $c != "" {f++} END {print f + 0}' "$out/survey.csv")"
