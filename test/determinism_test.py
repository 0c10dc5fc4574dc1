# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Same parameters, same bag: byte for byte, timestamps included (DESIGN sec. 4).

Float64 samples and /clock are compared as bytes. Other messages (the
parameter events) are compared as deserialised messages: their CDR alignment
padding is uninitialised memory, which once differed between two runs.
"""

import subprocess
import sys

from rosbags.rosbag2 import Reader


def _run(out):
    cmd = [sys.executable, '-m', 'plate_saturation.cli', 'run', 'mode1', '--out', str(out),
           '--duration', '3.0', '--no-plot', '--set', 'saturation_controller.enable_at=1.0',
           '--set', 'saturation_controller.disable_at=2.0',
           '--set', 'plant.excitation_noise=0.5']
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


BYTE_EXACT = ('std_msgs/msg/Float64', 'rosgraph_msgs/msg/Clock')


def _messages(bag):
    from rosbags.typesys import get_typestore, Stores
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    out = {}
    with Reader(bag) as reader:
        for conn, stamp, raw in reader.messages():
            if conn.msgtype in BYTE_EXACT:
                value = bytes(raw)
            else:
                value = repr(typestore.deserialize_cdr(raw, conn.msgtype))
            out.setdefault(conn.topic, []).append((stamp, value))
    return out


def test_two_runs_give_identical_bags(tmp_path):
    _run(tmp_path / 'a')
    _run(tmp_path / 'b')
    a = _messages(tmp_path / 'a' / 'bag')
    b = _messages(tmp_path / 'b' / 'bag')
    assert sorted(a) == sorted(b)
    for topic in a:
        assert a[topic] == b[topic], topic
    assert len(a['/sensor/strain']) == 6000
    assert len(a['/parameter_events']) == 2          # the switch-on and switch-off
