#!/bin/sh
# Installs the Python peers of the interop tests on a fresh machine (no ROS install needed):
#  - rosbags (CDR check, tests/interop/cdr.sh), playwright and pillow (report check,
#    tests/interop/report.sh) into the current python3;
#  - ROS 2 Jazzy rclpy + FastDDS from the PyPI `ros-jazzy-*` wheels into a venv (the wheels'
#    `ros-wheels-bootstrapper` sets LD_LIBRARY_PATH etc. from a .pth file, so no `source setup.bash`);
#  - the `cyclonedds` 0.10.2 binding, built against Debian's Cyclone DDS with its security plugins,
#    into a venv of its own ($GEARBOX_CYCLONE_SEC_VENV, default ~/.cache/gearbox_monitor/cyclone-sec-venv).
# The venv lives at $GEARBOX_ROS_VENV (default ~/.cache/gearbox_monitor/ros-venv); node.sh uses it.
# Python 3.11 or 3.12 (the wheels are cp311/cp312 manylinux_2_28 x86_64).
set -eu
VENV="${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}"
python3 -m pip install --quiet rosbags
# The report check (tests/interop/report.sh): Playwright drives Debian's /usr/bin/chromium (no browser
# download: `playwright install` is never run), Pillow reads the screenshots.
python3 -m pip install --quiet playwright pillow
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet ros-jazzy-rclpy ros-jazzy-std-msgs ros-jazzy-std-srvs ros-jazzy-diagnostic-msgs \
  ros-jazzy-rmw-fastrtps-cpp
# CycloneDDS (its Python binding, which bundles libddsc): the second DDS of the network tests
# (tests/net/peer.py).
"$VENV/bin/pip" install --quiet cyclonedds==11.0.1
# Zenoh's Python binding, the same version as the `zenoh` crate of `gearbox_monitor uplink`: the
# router and the central site of tests/interop/sites.sh.
"$VENV/bin/pip" install --quiet eclipse-zenoh==1.10.2
# Cyclone DDS 0.10.2 with its DDS Security plugins (Debian's cyclonedds-dev / libddsc0debian, which
# .ci/run installs): the secure interop peer of tests/it/node/security.rs
# (tests/interop/cyclone_secure_peer.py). Its Python binding of the same version is built from the
# sdist against the Debian install (CYCLONEDDS_HOME: include/, lib/, bin/ links), in a venv of its
# own: the 11.0.1 wheel above bundles a libddsc without security plugins.
SEC_VENV="${GEARBOX_CYCLONE_SEC_VENV:-$HOME/.cache/gearbox_monitor/cyclone-sec-venv}"
if [ -f /usr/include/dds/dds.h ] && ! "$SEC_VENV/bin/python" -c 'import cyclonedds.domain' 2>/dev/null; then
  CDDS_HOME="$HOME/.cache/gearbox_monitor/cyclone-home"
  mkdir -p "$CDDS_HOME"
  ln -sfn /usr/include "$CDDS_HOME/include"
  ln -sfn "/usr/lib/$(gcc -print-multiarch 2>/dev/null || echo x86_64-linux-gnu)" "$CDDS_HOME/lib"
  ln -sfn /usr/bin "$CDDS_HOME/bin"
  python3 -m venv "$SEC_VENV"
  CYCLONEDDS_HOME="$CDDS_HOME" "$SEC_VENV/bin/pip" install --quiet --no-binary cyclonedds cyclonedds==0.10.2
  "$SEC_VENV/bin/python" -c 'import cyclonedds.domain; print("cyclonedds 0.10.2 (Debian, with security plugins) ok")'
fi
# Python classes of our own messages (gearbox_monitor_msgs), without colcon.
sh "$(dirname "$0")/build_msgs.sh"
# Smoke test inside a private network namespace (rclpy.init starts DDS).
unshare --net sh -c "ip link set lo up; exec '$VENV/bin/python' -c 'import rclpy; rclpy.init(); rclpy.shutdown(); print(\"rclpy ok\")'"
