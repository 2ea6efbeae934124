#!/usr/bin/env python3
"""Reads tests/data/sample.mcap with rosbags (an independent rosbag2/MCAP/CDR implementation) and
checks every value and stamp against tests/data/sample.csv, the same simulated run as CSV.
rosbags wants a bag folder with metadata.yaml: argv[1] is a folder holding the .mcap, and the
metadata (rosbag2 format version 8) is written here."""
import sys, pathlib, csv
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
bag = pathlib.Path(sys.argv[1]); csvp = sys.argv[2]
rows = list(csv.DictReader(open(csvp)))
N = len(rows)

meta = f"""rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration: {{nanoseconds: 12000000000}}
  starting_time: {{nanoseconds_since_epoch: 1767225600000000000}}
  message_count: {2 * N}
  topics_with_message_count:
    - topic_metadata: {{name: /shaft_speed, type: std_msgs/msg/Float64, serialization_format: cdr, offered_qos_profiles: ''}}
      message_count: {N}
    - topic_metadata: {{name: /vibration/measured, type: std_msgs/msg/Float64, serialization_format: cdr, offered_qos_profiles: ''}}
      message_count: {N}
  compression_format: ''
  compression_mode: ''
  relative_file_paths: [{sorted(p.name for p in bag.glob('*.mcap'))[0]}]
  files: []
  custom_data: {{}}
  ros_distro: jazzy
"""
(bag / "metadata.yaml").write_text(meta)
ts = get_typestore(Stores.ROS2_JAZZY)
speeds, meas, t = [], [], []
with Reader(bag) as r:
    for conn, stamp, raw in r.messages():
        m = ts.deserialize_cdr(raw, conn.msgtype)
        (speeds if conn.topic == "/shaft_speed" else meas).append(m.data)
        if conn.topic == "/shaft_speed": t.append((stamp - 1767225600000000000) / 1e9)

assert len(rows) == len(speeds) == len(meas) == N, (len(rows), len(speeds), len(meas))
for i, row in enumerate(rows):
    assert float(row["speed_rad_s"]) == speeds[i], i
    assert float(row["measured_m"]) == meas[i], i
    assert abs(float(row["time_s"]) - t[i]) < 1e-9, i
print("rosbags reads", len(speeds) + len(meas), "messages, equal to the CSV sample")
