#!/bin/sh
# The interactive HTML reports in a real browser (no DDS): campbell, response, uq (its quickest
# case), replay and calibrate write report.html on small fast settings; tests/interop/report_check.py
# opens each in Debian's headless Chromium through Playwright and checks that it loads without
# console or page errors and without a request off the machine, that every figure drew its traces,
# that hovering a point shows a label, and that a screenshot (report.png) is not blank.
# replay of a raw recording (its polar plots) too.
# Needs /usr/bin/chromium (.ci/run installs it) and playwright + pillow in python3 (setup.sh).
# REPORT_OUT=DIR keeps the reports and screenshots there.
set -eu
cd "$(dirname "$0")/../.."
cargo build --release
BIN="${CARGO_TARGET_DIR:-target}/release/gearbox_monitor"
if [ -n "${REPORT_OUT:-}" ]; then
  OUT="$REPORT_OUT"
  mkdir -p "$OUT"
else
  OUT="$(mktemp -d)"
  trap 'rm -rf "$OUT"' EXIT
fi
fail() { echo "report.sh: FAIL: $*" >&2; exit 1; }
run() { # NAME ARGS...: runs a subcommand, keeps its output, checks that it names report.html
  name="$1"
  shift
  "$BIN" "$@" >"$OUT/$name.txt" 2>&1 || { cat "$OUT/$name.txt" >&2; fail "$name: exit code $?"; }
  grep -q "report.html" "$OUT/$name.txt" || fail "$name does not say it wrote report.html"
  [ -s "$OUT/$name/report.html" ] || fail "$name: no $OUT/$name/report.html"
}
run campbell campbell --speed-range 500:15000:30 --out "$OUT/campbell"
run response response --speed-range 5600:6100:101 --out "$OUT/response"
run uq uq --params mesh-stiffness --xi 0.05 --no-hybrid --mc 2000 --speed-range 5600:6100:51 --out "$OUT/uq"
run replay replay --input tests/data/sample.mcap --out "$OUT/replay"
# A healthy run long enough to calibrate on (sample.csv is too short: 301 pairs).
"$BIN" simulate --duration 20 --damping-loss 0 --out "$OUT/healthy.csv" >/dev/null
run calibrate calibrate --input "$OUT/healthy.csv" --out "$OUT/calibrate"
# A raw-signal recording with a keyphasor and a moved unbalance: the polar plots of the vector test.
"$BIN" simulate --waveforms --damping-loss 0 --unbalance-turn-deg 2 --out "$OUT/raw.mcap" >/dev/null
run raw replay --input "$OUT/raw.mcap" --out "$OUT/raw"
python3 tests/interop/report_check.py campbell="$OUT/campbell" response="$OUT/response" uq="$OUT/uq" \
  replay="$OUT/replay" calibrate="$OUT/calibrate" raw="$OUT/raw"
echo "report.sh: ok"
