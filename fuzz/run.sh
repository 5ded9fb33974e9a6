#!/usr/bin/env bash
# Runs every fuzz target in turn, one process at a time (docs/FUZZING.md), from a scratch
# corpus seeded with fuzz/seeds/<target>/, and prints a summary table.
#
#   fuzz/run.sh                       # every target, 600 s each
#   SECONDS_PER_TARGET=30 fuzz/run.sh log_csv stations
#   SANITIZER=none fuzz/run.sh        # without AddressSanitizer (cargo fuzz -s none)
#   FUZZ_ARGS="-fork=1 -ignore_crashes=1" fuzz/run.sh   # go on after a crash (still one process)
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`); RUSTC_BOOTSTRAP=1 lets the stable toolchain
# take the nightly flags cargo fuzz passes. fuzz/dicts/<target>.dict, where present, is passed
# as libFuzzer's -dict. Crashes land in fuzz/artifacts/<target>/;
# libFuzzer's full output in fuzz/logs/<target>.log.
set -euo pipefail
cd "$(dirname "$0")/.."
export RUSTC_BOOTSTRAP=1
seconds=${SECONDS_PER_TARGET:-600}
sanitizer=${SANITIZER:-address}
target_dir=${FUZZ_TARGET_DIR:-fuzz/target}
if [ $# -gt 0 ]; then
  targets=("$@")
else
  mapfile -t targets < <(cargo fuzz list)
fi
mkdir -p fuzz/logs
cargo fuzz build -s "$sanitizer" --target-dir "$target_dir"
summary=()
for t in "${targets[@]}"; do
  corpus=fuzz/corpus/$t
  mkdir -p "$corpus" "fuzz/artifacts/$t"
  cp -n fuzz/seeds/"$t"/* "$corpus"/ 2>/dev/null || true
  before=$(find "fuzz/artifacts/$t" -type f | wc -l)
  log=fuzz/logs/$t.log
  # A dictionary of the format's tokens (column names, keys, 1e308...), where there is one.
  dict=()
  if [ -f "fuzz/dicts/$t.dict" ]; then dict=(-dict="fuzz/dicts/$t.dict"); fi
  echo "== $t: ${seconds} s" >&2
  set +e
  cargo fuzz run -s "$sanitizer" --target-dir "$target_dir" "$t" "$corpus" -- \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "${dict[@]}" ${FUZZ_ARGS:-} >"$log" 2>&1
  rc=$?
  set -e
  after=$(find "fuzz/artifacts/$t" -type f | wc -l)
  # The last value libFuzzer printed of each figure (absent ones print as ?).
  last() { grep -o "$1" "$log" | tail -1 | grep -o '[0-9]*$' || true; }
  runs=$(last 'stat::number_of_executed_units: *[0-9]*')
  secs=$(last 'Done [0-9]* runs in [0-9]*')
  rate=$(last 'stat::average_exec_per_sec: *[0-9]*')
  cov=$(last 'cov: [0-9]*')
  ft=$(last 'ft: [0-9]*')
  files=$(find "$corpus" -type f | wc -l)
  summary+=("$(printf '%-14s %12s %8s %8s %7s %7s %8s %8s %4s' "$t" "${runs:-?}" "${secs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$files" "$((after - before))" "$rc")")
done
printf '%-14s %12s %8s %8s %7s %7s %8s %8s %4s\n' target runs seconds exec/s cov ft corpus crashes rc
printf '%s\n' "${summary[@]}"
