#!/bin/sh
# `gearbox_monitor demo` end to end on a short run, inside a private network namespace whose only
# interface is lo (DESIGN §5). Checks: it finishes by itself, every row got a prediction, the fault
# is detected and nothing was raised before it, the plot is written; the recorded MCAP replays
# offline to an alarm too. Needs root (unshare).
set -eu
cd "$(dirname "$0")/../.."
export RUST_LOG="${RUST_LOG:-error}"
cargo build --release
BIN="${CARGO_TARGET_DIR:-target}/release/gearbox_monitor"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
timeout 120 unshare --net sh -c 'ip link set lo up; exec "$0" demo --duration 6 --domain 41 --out "$1" --record "$1/run.mcap"' \
  "$BIN" "$OUT" | tee "$OUT/stdout"
fail() { echo "demo.sh: FAIL: $*" >&2; exit 1; }
grep -Eq '^([0-9]+) rows published, \1 predictions received' "$OUT/stdout" || fail "rows without a prediction"
grep -q 'alarms raised: [1-9][0-9]* (0 before the fault)' "$OUT/stdout" || fail "no alarm, or one before the fault"
grep -q '^fault detected at ' "$OUT/stdout" || fail "fault not detected"
grep -q "^plot: $OUT/demo.svg" "$OUT/stdout" || fail "no plot path"
[ -s "$OUT/demo.svg" ] || fail "empty plot"
"$BIN" replay --input "$OUT/run.mcap" --out "$OUT/replay" | tee "$OUT/replay.txt"
grep -q 'alarms raised: [1-9]' "$OUT/replay.txt" || fail "the recorded run does not replay to an alarm"
echo "demo.sh: ok"
