#!/usr/bin/env bash
# Peer benchmarks in one run (issue #8), on demand, not in CI:
#   gyrosurvey allan       vs allantools oadev  (octave taus on 10^6 and 10^7 samples, every tau on 10^5 and 10^6)
#   gyrosurvey trajectory  vs wellpathpy and welleng minimum curvature (10^5 and 10^6 stations)
# Whole-process wall time, median of 5 pairs, ratio theirs/ours pair by pair (bench/peers.py
# says how). The peers are installed from PyPI into a throwaway venv, removed on exit; the
# generated inputs stay in $PEERS_WORK (default /tmp/gyrosurvey-peers) to be reused.
#
#   bench/peers.sh                                   # everything, 5 pairs per case (allantools'
#                                                    #   every-tau run on 10^6 is ~30 min a run)
#   bench/peers.sh --only trajectory_1e6             # one case
#   bench/peers.sh --runs-case allan_all_1e6=1       # fewer pairs for one case
#
# Extra arguments go to bench/peers.py. The table is written to $PEERS_WORK/peers.md and every
# measurement to $PEERS_WORK/peers.json; BENCHMARKS.md records a run.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${PEERS_WORK:-/tmp/gyrosurvey-peers}"
mkdir -p "$work"
venv=$(mktemp -d)
trap 'rm -rf "$venv"' EXIT

cargo build --release --quiet --manifest-path "$root/Cargo.toml"
bin="${CARGO_TARGET_DIR:-$root/target}/release/gyrosurvey"

python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check allantools wellpathpy welleng pandas
"$venv/bin/python" "$root/bench/peers.py" --bin "$bin" --work "$work" \
    --md "$work/peers.md" --json "$work/peers.json" "$@"
