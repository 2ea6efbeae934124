#!/usr/bin/env bash
# Regenerates the README's pictures (docs/img/*.svg) from the built-in configuration:
#   campbell.svg — the Campbell diagram over 500–15000 r/min, 1X and 2X, coloured by damping ratio;
#   bands.svg    — the PCE bands of the bearing damping at ξ = 0.05, 0.10, 0.15 (the paper's Fig. 15);
#   demo.svg     — the commissioning demo: band, measurement, alarm (DDS on loopback only: it runs
#                  inside a private network namespace, so it needs root for `unshare`).
# Usage: bash docs/figures.sh   (about two minutes after a release build)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
BIN=target/release/gearbox_monitor
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
"$BIN" campbell --orders 1,2 --out "$OUT/campbell" >/dev/null
cp "$OUT/campbell/campbell.svg" docs/img/campbell.svg
"$BIN" uq --params bearing-damping --xi 0.05,0.1,0.15 --no-hybrid --out "$OUT/uq" >/dev/null
cp "$OUT/uq/bands_bearing_damping.svg" docs/img/bands.svg
unshare --net sh -c "ip link set lo up; exec '$BIN' demo --out '$OUT/demo'" >/dev/null
cp "$OUT/demo/demo.svg" docs/img/demo.svg
ls -l docs/img
