#!/bin/sh
# MCAP interop check (no DDS): rosbags reads our rosbag2 MCAP sample and must find the same values
# and stamps as the CSV sample of the same run. Needs: pip install rosbags (see setup.sh).
set -eu
cd "$(dirname "$0")/../.."
BAG="$(mktemp -d)"
trap 'rm -rf "$BAG"' EXIT
cp tests/data/sample.mcap "$BAG/sample.mcap"
exec "${PYTHON:-python3}" tests/interop/mcap_rosbags.py "$BAG" tests/data/sample.csv
