#!/bin/sh
# CDR interop check: our serde structs vs rosbags reading the same .msg files (no DDS involved).
# Needs: pip install rosbags   (see tests/interop/setup.sh)
set -eu
cd "$(dirname "$0")/../.."
export GEARBOX_CDR_CHECK="${GEARBOX_CDR_CHECK:-python3 tests/interop/cdr_check.py}"
# The default features: the test binary the test step built (without them, a second build of ~2 min).
cargo test --release --test it msgs_cdr -- --ignored --nocapture
