#!/bin/sh
# The long version of tests/interop/partition.sh: the peers with their DDS's own lease (CycloneDDS
# 10 s, Fast DDS 20 s), partitions of 15 s and 30 s (longer than those leases) and of half a lease,
# 10 % loss for 60 s. Prints one JSON object per run (recovery times, longest gap under loss).
#   bash benches/network.sh            # both pairs
# Needs root, iproute2, nftables and the venv of tests/interop/setup.sh; a release build.
set -eu
cd "$(dirname "$0")/.."
PY="${GEARBOX_RCLPY_PYTHON:-${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}/bin/python}"
export RUST_LOG="${RUST_LOG:-error}"
cargo build --release --bin gearbox_monitor
# CycloneDDS plant (10 s lease) cut for 15 s; Fast DDS plant (20 s lease) cut for 30 s.
python3 tests/net/partition.py --bin target/release/gearbox_monitor --python "$PY" \
  --plant cyclone --sub rclpy --lease 0 --short 5 --cut 15 --recover 40 --loss 10 --loss-time 60
python3 tests/net/partition.py --bin target/release/gearbox_monitor --python "$PY" \
  --plant rclpy --sub cyclone --lease 0 --short 10 --cut 30 --recover 40 --loss 10 --loss-time 60
