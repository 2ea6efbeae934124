#!/bin/sh
# The node across a virtual network that fails (tests/net/partition.py): three hosts (node, plant,
# subscriber) in network namespaces this script makes, joined by veth pairs through a bridge in a
# namespace of its own, so nothing touches the machine's interfaces (docs/design.md §DDS). The plant
# and the subscriber are cut off for longer than their DDS lease, for less, and 10 % of the plant's
# frames are dropped; after each heal the node must serve again by itself. Twice: a CycloneDDS plant
# with an rclpy (FastDDS) subscriber, and the other way round, both with a 3 s lease so that the
# partitions can be short (benches/network.sh runs the DDS defaults with longer ones); a second
# subscriber joins last and must get the alarm state in force.
# Then a network without multicast and ROS_STATIC_PEERS (tests/net/static_peers.py), and a secured
# node whose handshakes go unanswered for 14 s (tests/net/secure_handshake.py).
# Needs root, iproute2 and nftables, and the venvs of tests/interop/setup.sh (rclpy, cyclonedds, and
# cyclonedds with Cyclone's security plugins).
set -eu
cd "$(dirname "$0")/../.."
PY="${GEARBOX_RCLPY_PYTHON:-${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}/bin/python}"
SEC_PY="${GEARBOX_CYCLONE_SEC_PYTHON:-${GEARBOX_CYCLONE_SEC_VENV:-$HOME/.cache/gearbox_monitor/cyclone-sec-venv}/bin/python}"
export RUST_LOG="${RUST_LOG:-error}"
cargo build --release --bin gearbox_monitor
# The first pair's plant is 20 ± 5 ms away (a delay line, tests/net/delay.py), each way.
for pair in "cyclone rclpy 0.02" "rclpy cyclone 0"; do
  set -- $pair
  python3 tests/net/partition.py --bin target/release/gearbox_monitor --python "$PY" \
    --plant "$1" --sub "$2" --lease 3 --cut 10 --recover 15 --loss 10 --loss-time 10 \
    --delay "$3" --jitter 0.005
done
# A container of three gearboxes (run --fleet) on the node host, through the same faults: every
# gearbox must recover, and each one's journal hold what its subscriber saw.
python3 tests/net/partition.py --bin target/release/gearbox_monitor --python "$PY" \
  --plant cyclone --sub rclpy --lease 3 --cut 10 --recover 15 --loss 10 --loss-time 10 --fleet 3
# A bridge that drops every multicast frame: discovery only through ROS_STATIC_PEERS (the node's
# own unicast announcements, and the peers'), on SUBNET and on LOCALHOST; without them nothing.
python3 tests/net/static_peers.py --bin target/release/gearbox_monitor --python "$PY"
# DDS Security: the node's frames dropped while four secured Cyclone peers start; every handshake
# it began must complete once the network is whole (vendor/rustdds/PATCHES.md, 15).
python3 tests/net/secure_handshake.py --bin target/release/gearbox_monitor --python "$SEC_PY"
