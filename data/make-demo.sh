#!/bin/sh
# Regenerates the bundled demo point survey (data/demo-point.csv and its truth) from
# the well plan and the sensor model beside it: a realistic MEMS probe (bias 3 deg/h,
# drift 1 deg/h per hour, ARW 0.01 deg/sqrt(h)) at latitude 61.2 N (Khanty-Mansi),
# 5 Hz, 40 s per frame position. Seeded: the output is the same byte for byte.
set -eu
cd "$(dirname "$0")/.."
cargo run --release --quiet -- simulate point \
    --stations data/demo-point.stations.csv \
    --sensor data/demo-point.sensor.json \
    --latitude 61.2 --rate 5 --tau 40 --seed 2023 \
    -o data/demo-point.csv --truth data/demo-point.truth.csv -q
