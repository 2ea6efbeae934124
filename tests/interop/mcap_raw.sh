#!/bin/sh
# Raw-signal MCAP interop (no DDS): rosbags reads a recording of `simulate --waveforms`, and
# gearbox_monitor tracks a recording that rosbags wrote (its 1X amplitude within 1 % of the truth).
# Needs: pip install rosbags numpy (see setup.sh).
set -eu
cd "$(dirname "$0")/../.."
DIR="$(mktemp -d)"
trap 'rm -rf "$DIR"' EXIT
mkdir -p "$DIR/ours" "$DIR/theirs"
cargo build --release --quiet
BIN=target/release/gearbox_monitor
"$BIN" simulate --waveforms --duration 4 --out "$DIR/ours/raw.mcap" >/dev/null
# The script's report is shown and its TRUTH= line kept. (Not `tee /dev/stderr`: when stderr is a
# file, that reopens it and truncates what was logged before.)
"${PYTHON:-python3}" tests/interop/mcap_raw.py "$DIR/ours" "$DIR/theirs" msg/msg > "$DIR/report.txt"
cat "$DIR/report.txt" >&2
TRUTH=$(sed -n 's/^TRUTH=//p' "$DIR/report.txt")
"$BIN" replay --input "$DIR/theirs/bag" --out "$DIR/replay"
# Every 1X block after the first: within 1 % of the truth.
awk -F, -v truth="$TRUTH" 'NR > 1 && $5 == "order1_x" { n++; if (n > 1) { e = ($9 - truth) / truth; if (e < 0) e = -e; if (e > worst) worst = e } }
  END { printf "rosbags-written recording: %d 1X blocks, worst amplitude error %.4f %%\n", n, 100 * worst;
        if (n < 20 || worst > 0.01) exit 1 }' "$DIR/replay/tracked.csv"
