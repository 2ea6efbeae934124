#!/usr/bin/env python3
"""Raw-signal recordings against rosbags (an independent rosbag2/MCAP/CDR implementation).

Usage: mcap_raw.py OURS_DIR THEIRS_DIR MSG_DIR

1. rosbags reads our recording (OURS_DIR holds the .mcap written by `gearbox_monitor simulate
   --waveforms`), taking the message definitions from the file's own schemas (AnyReader), and must
   find every Waveform, Keyphasor and speed message, well formed.
2. rosbags writes a recording of its own (THEIRS_DIR, rosbag2 MCAP): a probe waveform of a
   constant-speed shaft with a 1X component of known amplitude, and the keyphasor; the caller then
   replays it with gearbox_monitor and checks the tracked amplitude (printed here: TRUTH=...).
"""
import math
import pathlib
import sys

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ours, theirs, msg_dir = map(pathlib.Path, sys.argv[1:4])
mcap = sorted(ours.glob("*.mcap"))[0]

# rosbag2 wants metadata.yaml beside the .mcap; the counts are not checked by the reader.
(ours / "metadata.yaml").write_text(f"""rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration: {{nanoseconds: 0}}
  starting_time: {{nanoseconds_since_epoch: 0}}
  message_count: 0
  topics_with_message_count:
    - topic_metadata: {{name: /vibration/waveform, type: gearbox_monitor_msgs/msg/Waveform, serialization_format: cdr, offered_qos_profiles: ''}}
      message_count: 0
    - topic_metadata: {{name: /keyphasor, type: gearbox_monitor_msgs/msg/Keyphasor, serialization_format: cdr, offered_qos_profiles: ''}}
      message_count: 0
    - topic_metadata: {{name: /shaft_speed, type: std_msgs/msg/Float64, serialization_format: cdr, offered_qos_profiles: ''}}
      message_count: 0
  compression_format: ''
  compression_mode: ''
  relative_file_paths: [{mcap.name}]
  files: []
  custom_data: {{}}
  ros_distro: jazzy
""")
counts = {}
nodes = {}
last_pulse = 0.0
with AnyReader([ours]) as r:
    for conn, stamp, raw in r.messages():
        m = r.deserialize(raw, conn.msgtype)
        counts[conn.topic] = counts.get(conn.topic, 0) + 1
        if conn.topic == "/vibration/waveform":
            assert m.sample_rate == 25600.0, m.sample_rate
            assert len(m.samples) == 2560, len(m.samples)
            assert np.all(np.isfinite(m.samples))
            nodes[m.sensor] = (m.node, m.direction, m.quantity)
        elif conn.topic == "/keyphasor":
            for p in m.pulses:
                t = p.sec + p.nanosec * 1e-9
                assert t > last_pulse, (t, last_pulse)
                last_pulse = t
        elif conn.topic == "/shaft_speed":
            assert 580.0 < m.data < 650.0, m.data
assert counts.get("/vibration/waveform", 0) > 0 and counts.get("/keyphasor", 0) > 0, counts
assert set(nodes) == {"probe_x", "accel_x"}, nodes
print("rosbags reads our raw recording:", counts, nodes)

# 2. Their recording: probe_x at 5800 r/min, x = A cos(theta + 0.4) + 0.2 A cos(2 theta), 4 s.
ts = get_typestore(Stores.ROS2_JAZZY)
add = {}
for f in sorted(msg_dir.glob("*.msg")):
    add.update(get_types_from_msg(f.read_text(), f"gearbox_monitor_msgs/msg/{f.stem}"))
ts.register(add)
Waveform = ts.types["gearbox_monitor_msgs/msg/Waveform"]
Keyphasor = ts.types["gearbox_monitor_msgs/msg/Keyphasor"]
Header = ts.types["std_msgs/msg/Header"]
Time = ts.types["builtin_interfaces/msg/Time"]
A, fs, rpm, t0 = 2.5e-5, 25600.0, 5800.0, 1767225600.0
w = rpm * 2 * math.pi / 60
node, direction, quantity = nodes["probe_x"]
out = theirs / "bag"
with Writer(out, version=8, storage_plugin=StoragePlugin.MCAP) as wr:
    cw = wr.add_connection("/vibration/waveform", "gearbox_monitor_msgs/msg/Waveform", typestore=ts)
    ck = wr.add_connection("/keyphasor", "gearbox_monitor_msgs/msg/Keyphasor", typestore=ts)
    period = 2 * math.pi / w
    for step in range(40):
        a = step * 0.1
        n = np.arange(2560)
        t = a + n / fs
        x = A * np.cos(w * t + 0.4) + 0.2 * A * np.cos(2 * w * t)
        pulses = [k * period for k in range(int(a / period), int((a + 0.1) / period) + 1)
                  if a <= k * period < a + 0.1]
        stamp = lambda s: Time(sec=int(math.floor(t0 + s)), nanosec=int(round((t0 + s) % 1 * 1e9)) % 1000000000)
        ns = int((t0 + a + 0.1) * 1e9)
        wr.write(ck, ns, ts.serialize_cdr(
            Keyphasor(header=Header(stamp=stamp(a), frame_id=""), pulses=[stamp(p) for p in pulses]),
            "gearbox_monitor_msgs/msg/Keyphasor"))
        wr.write(cw, ns + 1, ts.serialize_cdr(
            Waveform(header=Header(stamp=stamp(a), frame_id=""), sensor="probe_x", node=node,
                     direction=direction, quantity=quantity, sample_rate=fs,
                     samples=x.astype(np.float64)),
            "gearbox_monitor_msgs/msg/Waveform"))
print(f"TRUTH={A}")
