# Copyright 2026 The plate_saturation authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""Reading the bags a run records: info, Float64 series, CSV export.

Built on ``rosbags.rosbag2.Reader`` (MCAP and sqlite3 alike). Float64
payloads are decoded straight from their CDR bytes; every other type goes
through the rosbags typestore.
"""

import csv
from pathlib import Path
import struct

import numpy as np

__all__ = ['bag_info', 'read_float64', 'read_parameter_events', 'export_csv']

_LE = struct.Struct('<4xd')
_BE = struct.Struct('>4xd')


def _decode(raw) -> float:
    return (_LE if raw[1] & 1 else _BE).unpack_from(raw)[0]


def read_float64(path, topics=None) -> dict:
    """Float64 topics of a bag as ``{topic: (t_seconds, values)}`` arrays."""
    from rosbags.rosbag2 import Reader
    with Reader(Path(path)) as reader:
        conns = [c for c in reader.connections if c.msgtype == 'std_msgs/msg/Float64'
                 and (topics is None or c.topic in topics)]
        data = {c.topic: ([], []) for c in conns}
        if not conns:
            return {}
        for conn, stamp, raw in reader.messages(connections=conns):
            ts, vs = data[conn.topic]
            ts.append(stamp)
            vs.append(_decode(raw))
    return {topic: (np.asarray(ts, dtype=np.int64) * 1e-9, np.asarray(vs))
            for topic, (ts, vs) in data.items()}


def read_parameter_events(path) -> list:
    """``/parameter_events`` of a bag: a list of dicts (t, node, changed values)."""
    from rosbags.rosbag2 import Reader
    from .recording import _typestore
    store = _typestore()
    events = []
    with Reader(Path(path)) as reader:
        conns = [c for c in reader.connections if c.topic == '/parameter_events']
        if not conns:
            return events
        for conn, stamp, raw in reader.messages(connections=conns):
            msg = store.deserialize_cdr(raw, conn.msgtype)
            values = {}
            for p in list(msg.new_parameters) + list(msg.changed_parameters):
                values[p.name] = _parameter_value(p.value)
            events.append({'t': stamp * 1e-9, 'node': msg.node, 'values': values})
    return events


def _parameter_value(v):
    kind = v.type
    return {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value,
            5: list(v.byte_array_value), 6: list(v.bool_array_value),
            7: list(v.integer_array_value), 8: list(v.double_array_value),
            9: list(v.string_array_value)}.get(kind)


def bag_info(path, parameters=False) -> dict:
    """Topics, types, counts, duration and storage of a bag.

    With ``parameters``, also the parameter changes recorded on
    ``/parameter_events`` and, when the bag sits in a run directory, the
    parameters in effect at the start (``params.yaml`` beside it).
    """
    from rosbags.rosbag2 import Reader
    with Reader(Path(path)) as reader:
        topics = {c.topic: {'type': c.msgtype, 'count': c.msgcount}
                  for c in reader.connections}
        for c in reader.connections:
            qos = c.ext.offered_qos_profiles
            if qos:
                topics[c.topic]['qos'] = {'reliability': qos[0].reliability.name,
                                          'history': qos[0].history.name,
                                          'depth': qos[0].depth,
                                          'durability': qos[0].durability.name}
        meta = _metadata(path)
        info = {'path': str(path), 'storage': meta.get('storage_identifier'),
                'version': meta.get('version'),
                'duration_s': reader.duration * 1e-9, 'start_s': reader.start_time * 1e-9,
                'message_count': reader.message_count, 'topics': topics}
    if parameters:
        import yaml
        info['parameter_changes'] = [
            e for e in read_parameter_events(path) if e['values']]
        params = Path(path).parent / 'params.yaml'
        if params.is_file():
            info['parameters_at_start'] = yaml.safe_load(params.read_text())
    return info


def _metadata(path) -> dict:
    import yaml
    meta = Path(path) / 'metadata.yaml'
    if not meta.is_file():
        return {}
    return (yaml.safe_load(meta.read_text()) or {}).get('rosbag2_bagfile_information', {})


def export_csv(path, out) -> list:
    """Write one CSV per Float64 topic (t_s, value) into directory ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for topic, (t, v) in read_float64(path).items():
        name = topic.strip('/').replace('/', '__') + '.csv'
        with open(out / name, 'w', newline='') as f:
            w = csv.writer(f)
            w.writerow(['t_s', topic])
            w.writerows(zip(t.tolist(), v.tolist()))
        written.append(out / name)
    return written
