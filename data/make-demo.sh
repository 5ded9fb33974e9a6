#!/bin/sh
# Regenerates every generated file of data/ (data/README.md says what each one is):
#
# - the demo point survey (data/demo-point.csv and its truth) from the well plan and the
#   sensor model beside it: a realistic MEMS probe (bias 3 deg/h, drift 1 deg/h per hour,
#   ARW 0.01 deg/sqrt(h)) at latitude 61.2 N (Khanty-Mansi), 5 Hz, 40 s per frame position;
# - a second run of the same well with the same probe (data/demo-point-run2.csv);
# - the survey of the hole deepened below the demo's TD, as JSON Lines, by a probe with a
#   g-sensitive gyro and the factory calibration that removes it (data/tie-on.jsonl,
#   data/probe.cal.json);
# - a static gyro record of the demo probe for `allan` (data/static.csv);
# - a short log with four damaged rows for `ingest --skip-bad-rows` (data/bad-rows.csv);
# - the NIST NBS14 1000-point record (data/nbs14.csv).
#
# Seeded and deterministic: the outputs are the same byte for byte (tests/readme.rs runs
# this script with the test build and compares every file with the committed one).
# GYROSURVEY names the binary to use; by default `cargo run --release`. Needs only a POSIX
# shell and awk.
set -eu
cd "$(dirname "$0")/.."

gyrosurvey() {
    if [ -n "${GYROSURVEY:-}" ]; then
        "$GYROSURVEY" "$@"
    else
        cargo run --release --quiet -- "$@"
    fi
}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The demo survey (the in-run) and a second run of the same well (another seed).
gyrosurvey simulate point --stations data/demo-point.stations.csv \
    --sensor data/demo-point.sensor.json \
    --latitude 61.2 --rate 5 --tau 40 --seed 2023 \
    -o data/demo-point.csv --truth data/demo-point.truth.csv -q
gyrosurvey simulate point --stations data/demo-point.stations.csv \
    --sensor data/demo-point.sensor.json \
    --latitude 61.2 --rate 5 --tau 40 --seed 2024 \
    -o data/demo-point-run2.csv --truth data/demo-point-run2.truth.csv -q

# The deepened hole, 1530 to 1800 m, as JSON Lines; the sensor file gives 5 Hz and 40 s.
# The log's `calibration` metadata names probe.cal.json.
gyrosurvey simulate point --stations data/tie-on.stations.csv \
    --sensor data/probe.sensor.json \
    --latitude 61.2 --seed 2025 --write-calibration data/probe.cal.json \
    --jsonl -o data/tie-on.jsonl --truth data/tie-on.truth.csv -q

# A static record: a level station at MD 0 rests 3600 s (--settle) and then holds its
# first frame position for --tau; its first 7200 s (36000 samples at 5 Hz) are kept, and
# the metadata keys of a point survey's timing (mode, tau_s, turn_time_s) dropped.
gyrosurvey simulate point --md 0 --inclination-deg 0 --azimuth-deg 0 --toolface-deg 0 \
    --sensor data/demo-point.sensor.json \
    --latitude 61.2 --rate 5 --settle 3600 --tau 3600 --seed 2023 \
    -o "$tmp/static-station.csv" -q
awk -F, '
    /^# (mode|tau_s|turn_time_s) = / { next }
    /^#/ || /^t_s,/ || $1 < 7200 { print }
' "$tmp/static-station.csv" > data/static.csv

# One station, then four rows damaged in the four ways a row can be bad: a cell that is
# not a number, a row cut short, a NaN, a time that does not increase.
gyrosurvey simulate point --md 1000 --inclination-deg 30 --azimuth-deg 120 --toolface-deg 20 \
    --sensor data/demo-point.sensor.json \
    --latitude 61.2 --rate 5 --tau 40 --seed 2026 \
    -o "$tmp/one-station.csv" -q
awk -F, -v OFS=, '
    /^#/ || /^t_s,/ { print; next }
    { row++ }
    row == 150 { $4 = "ERR" }
    row == 400 { print $1, $2, $3; next }
    row == 650 { $7 = "NaN" }
    row == 900 { $1 = last }
    { last = $1; print }
' "$tmp/one-station.csv" > data/bad-rows.csv

# NIST SP 1065 (p. 108) NBS14, 1000 points: n[0] = 1234567890,
# n[i+1] = 16807 n[i] mod 2147483647, y[i] = n[i] / 2147483647, tau0 = 1 s. Integer
# arithmetic exact in doubles (16807 n < 2^53); 17 significant digits read back exactly.
awk 'BEGIN {
    print "# source = NIST SP 1065 (Riley 2008) p. 108: the NBS14 1000-point frequency record, tau0 = 1 s"
    print "t_s,y"
    n = 1234567890
    for (i = 0; i < 1000; i++) {
        printf "%d,%.17g\n", i, n / 2147483647
        n = (16807 * n) % 2147483647
    }
}' > data/nbs14.csv
