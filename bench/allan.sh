#!/usr/bin/env bash
# Allan-deviation benchmarks (issue #5) against allantools, on the same files in one run.
#
#   bench/allan.sh            # 10^7-row CSV octave OADEV; every tau on 10^6 (us) and 10^5 (both)
#   FULL=1 bench/allan.sh     # also allantools' every-tau OADEV on 10^6 samples (about 20 min)
#
# allantools goes into a throwaway venv under a temporary directory (pip install
# allantools), removed on exit. Prints one line per measurement and the ratios; the
# figures are recorded in docs/ALLAN.md.
set -euo pipefail
cd "$(dirname "$0")/.."
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target}
cargo build --release -q
BIN="$CARGO_TARGET_DIR/release/gyrosurvey"

python3 -m venv "$TMP/venv"
"$TMP/venv/bin/pip" install -q allantools >/dev/null
PY="$TMP/venv/bin/python"
"$PY" -c 'import allantools, numpy; print("allantools", allantools.__version__, "numpy", numpy.__version__)'

# White rate noise in deg/h at 100 Hz, seeded: t_s,gyro_dph.
"$PY" - "$TMP" <<'PY'
import sys, numpy as np
d = sys.argv[1]
rng = np.random.default_rng(5)
for name, n in (("1e7", 10**7), ("1e6", 10**6), ("1e5", 10**5)):
    y = rng.normal(0.0, 3.0, n)
    t = np.arange(n) * 0.01
    np.savetxt(f"{d}/white{name}.csv", np.column_stack([t, y]), fmt=["%.2f", "%.6f"], delimiter=",",
               header="t_s,gyro_dph", comments="")
    np.save(f"{d}/white{name}.npy", np.loadtxt(f"{d}/white{name}.csv", delimiter=",", skiprows=1)[:, 1])
PY

ours() { # label, args...: wall time and peak memory of the whole command
  local label=$1; shift
  /usr/bin/time -f "%e %M" -o "$TMP/t" "$BIN" allan "$@" --format json -q -o "$TMP/out.json"
  read -r wall kb < "$TMP/t"
  echo "gyrosurvey $label: ${wall} s wall, peak RSS $((kb / 1024)) MiB"
  echo "$wall" > "$TMP/ours_$label"
}

theirs() { # label, npy, taus: computation only (the array is loaded before the clock starts)
  "$PY" - "$TMP/$2" "$3" "$TMP/theirs_$1" <<'PY'
import sys, time, numpy as np, allantools
y = np.load(sys.argv[1])
t0 = time.perf_counter()
allantools.oadev(y, rate=100.0, data_type="freq", taus=sys.argv[2])
dt = time.perf_counter() - t0
open(sys.argv[3], "w").write(f"{dt}\n")
PY
  echo "allantools $1: $(cat "$TMP/theirs_$1") s computation"
}

ours octave_1e7 "$TMP/white1e7.csv" --kind oadev --taus octave
theirs octave_1e7 white1e7.npy octave
ours all_1e5 "$TMP/white1e5.csv" --kind oadev --taus all
theirs all_1e5 white1e5.npy all
ours all_1e6 "$TMP/white1e6.csv" --kind oadev --taus all
if [ "${FULL:-0}" = 1 ]; then theirs all_1e6 white1e6.npy all; fi

for k in octave_1e7 all_1e5 all_1e6; do
  if [ -f "$TMP/theirs_$k" ]; then
    awk -v a="$(cat "$TMP/theirs_$k")" -v b="$(cat "$TMP/ours_$k")" -v k="$k" \
      'BEGIN { printf "ratio %s: allantools computation / gyrosurvey whole command = %.1f\n", k, a / b }'
  fi
done
