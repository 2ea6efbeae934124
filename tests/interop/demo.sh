#!/bin/sh
# `gearbox_monitor demo` end to end on a short run (24 s at 50 Hz: three cycles of 8 s), inside a
# private network namespace whose only interface is lo (docs/design.md §DDS). Checks: it finishes by
# itself, every row got a prediction, the node commissioned itself (calibrated during the first
# cycle), the fault is detected, warned of and diagnosed, and nothing was raised before it, the tracked channels of the raw
# signals serve the calibration and see the fault at 1X only, the plot and the interactive report
# are written (the report opened in headless Chromium by report_check.py); the
# recorded MCAP replays offline with the same commissioning to the same single alarm. Needs root.
set -eu
cd "$(dirname "$0")/../.."
export RUST_LOG="${RUST_LOG:-error}"
cargo build --release
BIN="${CARGO_TARGET_DIR:-target}/release/gearbox_monitor"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
timeout 120 unshare --net sh -c 'ip link set lo up; exec "$0" demo --duration 24 --rate 50 --domain 41 --out "$1" --record "$1/run.mcap"' \
  "$BIN" "$OUT" | tee "$OUT/stdout"
fail() { echo "demo.sh: FAIL: $*" >&2; exit 1; }
grep -Eq '^([0-9]+) rows published, \1 predictions received' "$OUT/stdout" || fail "rows without a prediction"
grep -q '^calibrated at ' "$OUT/stdout" || fail "the node did not calibrate itself"
[ -s "$OUT/calibration.json" ] || fail "no calibration file"
grep -q 'alarms raised: [1-9][0-9]* (0 before the fault)' "$OUT/stdout" || fail "no alarm, or one before the fault"
grep -q '^fault detected at ' "$OUT/stdout" || fail "fault not detected"
# The early warning (~/alert): raised after the fault, never before it.
grep -q '^  early warning at .* s after the fault: the measurements moved up' "$OUT/stdout" || fail "no early warning of the fault"
if grep -q '^  early warning at .*, -[0-9.]* s after the fault' "$OUT/stdout"; then fail "an early warning before the fault"; fi
# The diagnosis (~/diagnosis): the bearing-damping fault is named, alone or in the set the data
# cannot tell apart.
grep -q '^diagnoses received: [1-9]' "$OUT/stdout" || fail "no diagnosis"
grep -q '^  last diagnosis of channel measured at .* s after the fault, .*bearing damping' "$OUT/stdout" || fail "the diagnosis does not name bearing damping"
# The raw signals: both tracked channels serve the carried-over calibration; the bearing-damping
# fault shows at 1X and not at the mesh order.
grep -Eq '^channel order1_x \(order 1\): [1-9][0-9]* blocks tracked, band of calibration [1-9][0-9]*; alarms raised [1-9][0-9]* \(0 before the fault\); fault detected' "$OUT/stdout" || fail "1X channel"
grep -Eq '^channel mesh_x \(order 46\): [1-9][0-9]* blocks tracked, band of calibration [1-9][0-9]*; alarms raised 0 ' "$OUT/stdout" || fail "mesh channel"
grep -q "^plot: $OUT/demo.svg" "$OUT/stdout" || fail "no plot path"
[ -s "$OUT/demo.svg" ] || fail "empty plot"
grep -q "^report: $OUT/report.html" "$OUT/stdout" || fail "no report path"
# The interactive report in headless Chromium, as tests/interop/report.sh checks the others.
python3 tests/interop/report_check.py demo="$OUT"
"$BIN" replay --commission --input "$OUT/run.mcap" --out "$OUT/replay" | tee "$OUT/replay.txt"
grep -q 'calibrated on' "$OUT/replay.txt" || fail "the replay did not commission"
grep -q 'alarms raised: 1$' "$OUT/replay.txt" || fail "the recorded run does not replay to one alarm"
grep -q '^early warnings (CUSUM on the residual, both ways): 1$' "$OUT/replay.txt" || fail "the recorded run does not replay to one early warning"
grep -q '^diagnoses of the changes: [1-9]' "$OUT/replay.txt" || fail "the recorded run does not replay to a diagnosis"
grep -q '^  diagnosis at .*bearing damping' "$OUT/replay.txt" || fail "the replayed diagnosis does not name bearing damping"
[ -s "$OUT/replay/diagnosis.json" ] || fail "no diagnosis.json"
echo "demo.sh: ok"
