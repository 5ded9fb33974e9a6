#!/bin/sh
# Redraws the figures of docs/REPORT.md from the bundled data (run from the repository root
# after `cargo build --release`; needs chromium and pdftoppm from poppler-utils).
set -eu
G=${G:-target/release/gyrosurvey}
F=docs/figures
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# The command-line plots, as SVG (their PNG is rasterised from the same SVG).
$G allan data/static.csv --latitude 61.2 --station-budget-s 240 --plot $F/allan.svg -q > /dev/null
$G trajectory data/demo-point.stations.csv --budget data/models/probe-point.model.json --plot $F/trajectory.svg -q > /dev/null
$G compare data/demo-point.csv data/demo-point-run2.csv --plot $F/compare.svg -q > /dev/null || true
$G budget --stations data/demo-point.stations.csv --model probe --plot $F/budget.svg -q > /dev/null
# The report of the README's command, its plots as stand-alone SVG files, its screen view
# and its first two printed A4 pages.
$G survey data/demo-point.csv --datum-elevation-m 32.5 --depth-reference RKB \
  --prepared-by "A. Surveyor" --prepared-date 2026-12-25 --report "$T/report.html" -q -o /dev/null
python3 - "$T/report.html" "$F" <<'PY'
import re, sys
html = open(sys.argv[1]).read()
names = ["report-plan", "report-section", "report-inclination-azimuth", "report-earth-rate"]
for name, m in zip(names, re.finditer(r"<svg .*?</svg>", html, re.S)):
    svg = m.group(0).replace("<svg ", '<svg xmlns="http://www.w3.org/2000/svg" ', 1)
    open(f"{sys.argv[2]}/{name}.svg", "w").write(svg + "\n")
PY
chrome="chromium --headless --no-sandbox --disable-gpu --no-first-run --user-data-dir=$T/profile"
$chrome --screenshot="$F/report-screen.png" --window-size=1200,2600 "file://$T/report.html" 2> /dev/null
$chrome --print-to-pdf="$T/report.pdf" --no-pdf-header-footer "file://$T/report.html" 2> /dev/null
pdftoppm -png -r 60 -f 1 -l 2 "$T/report.pdf" "$T/page"
mv "$T"/page-*1.png "$F/report-page1.png"
mv "$T"/page-*2.png "$F/report-page2.png"
