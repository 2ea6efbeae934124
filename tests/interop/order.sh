#!/bin/sh
# Order-tracking check against numpy (no DDS): examples/order_track.rs writes a 40 s run-up at
# 20 dB SNR and our block estimates; tests/interop/order_check.py fits its own least squares per
# block with numpy (its own θ(t) from the pulses) and compares both with the truth.
# Needs numpy: the venv of tests/interop/setup.sh (GEARBOX_ROS_VENV) has it.
set -eu
cd "$(dirname "$0")/../.."
PYTHON="${PYTHON:-${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}/bin/python}"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
cargo run --release --example order_track -- "$OUT"
"$PYTHON" tests/interop/order_check.py "$OUT"
