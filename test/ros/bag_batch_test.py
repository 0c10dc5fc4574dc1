# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""bag/batch.py: a batch of Float64 messages written as rosbags writes them one by one.

The batched path writes MCAP Message records with numpy into rosbags' own open chunk;
it must give the very file rosbags' per-message ``write`` gives (MCAP and sqlite3), and
the recorder's batched tap must stamp a frame as its per-message tap does.
"""

import array
import hashlib
from pathlib import Path

import numpy as np
from plate_saturation.bag.batch import write_float64s, write_tapped
from plate_saturation.bag.qos import qos_to_rosbags
from plate_saturation.bag.recorder import BagRecorder
from plate_saturation.bag.types import typestore
from plate_saturation.bag.writer import CheckpointWriter
from plate_saturation.nodes.transport import sample_qos
from plate_saturation.wire import CDR_HEADER, decode_stamp, FLOAT64
import pytest
import rclpy
from rosbags.rosbag2 import Reader


def _write(path, storage, batched, library_close=False):
    path.parent.mkdir(parents=True)
    writer = CheckpointWriter(path, storage=storage, flush_interval=0.0)
    writer.open()
    if library_close and 'close_chunk' in vars(writer.writer.storage):
        del writer.writer.storage.close_chunk          # rosbags' own method again
    ts = typestore()
    conns = [writer.add_connection(f'/t{i}', 'std_msgs/msg/Float64', typestore=ts,
                                   offered_qos_profiles=[qos_to_rosbags(sample_qos())])
             for i in range(3)]
    rng = np.random.default_rng(1)
    for block in range(40):
        for i, conn in enumerate(conns):
            stamps = (block * 100 + np.arange(100)) * 500_000 + i
            values = rng.standard_normal(100)
            if batched == 'mixed' and block % 3 == 1:
                # a message of its own between two batches of a channel: the chunk's
                # index then holds the library's tuples and the batches' arrays
                writer.write(conn, int(stamps[0]), FLOAT64.pack(CDR_HEADER, values[0]))
                write_float64s(writer, conn, stamps[1:], values[1:])
            elif batched:
                write_float64s(writer, conn, stamps, values)
            else:
                for t, v in zip(stamps.tolist(), values.tolist()):
                    writer.write(conn, t, FLOAT64.pack(CDR_HEADER, v))
    writer.close()
    storage_file = next(p for p in Path(path).iterdir() if p.suffix in ('.mcap', '.db3'))
    return storage_file


@pytest.mark.parametrize('storage,batched', [('mcap', True), ('sqlite3', True),
                                             ('mcap', 'mixed')])
def test_batch_gives_the_librarys_file(tmp_path, storage, batched):
    # the same bag name: it is written into the file
    # batched with the numpy chunk close, against the library's per-message path with
    # its own chunk close (bag/batch.py: write_float64s, close_chunk)
    a = _write(tmp_path / 'batched' / 'bag', storage, batched)
    b = _write(tmp_path / 'single' / 'bag', storage, False, library_close=True)
    if storage == 'mcap':
        assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    with Reader(a.parent) as ra, Reader(b.parent) as rb:
        assert [(c.topic, t, bytes(d)) for c, t, d in ra.messages()] == \
            [(c.topic, t, bytes(d)) for c, t, d in rb.messages()]
        assert ra.message_count == 3 * 40 * 100


def test_batched_tap_stamps_as_the_per_message_tap(tmp_path):
    rclpy.init()
    try:
        names = ['/plant/gage_voltage', '/plant/modes/mode1/displacement',
                 '/estimator/frequency', '/clock']
        rng = np.random.default_rng(2)
        frames = []
        tick = 0
        for k in range(6):
            # the fourth frame without a /clock tick (a tick every 1000 samples at 100 kHz,
            # frames of about 1100): its events are written all the same
            ids = rng.choice([0, 0, 0, 0, 1, 2] + ([3] if k != 3 else []), size=997)
            vals = rng.standard_normal(997)
            for j in np.flatnonzero(ids == 3):       # /clock: its nanoseconds, increasing
                tick += 5_000_000
                vals[j] = tick
            frames.append((array.array('H', ids.tolist()), array.array('d', vals.tolist())))
        bags = []
        for mode in ('batched', 'single'):
            rec = BagRecorder(tmp_path / mode, topics=[], sample_rate=2000.0,
                              sample_topics=[names[0], names[1] + ':4'], start_time=0.0,
                              flush_interval=0.0)
            for name in names:
                rec.add_tapped(name)
            for ids, vals in frames:
                if mode == 'batched':
                    write_tapped(rec, names, ids, vals)
                else:
                    for i, v in zip(ids, vals):
                        rec.write_value(names[i], v)
            counts = dict(rec.counts)
            rec.close()
            rec.destroy_node()
            bags.append((tmp_path / mode, counts))
        (a, ca), (b, cb) = bags
        assert ca == cb
        with Reader(a) as ra, Reader(b) as rb:
            got = sorted((c.topic, t, bytes(d)) for c, t, d in ra.messages())
            want = sorted((c.topic, t, bytes(d)) for c, t, d in rb.messages())
        assert got == want
        events = [t for topic, t, _ in want if topic == names[2]]
        assert len(events) > 100 and len(set(events)) > 10      # stamped between samples
        assert ca[names[2]] == sum(int((np.asarray(ids) == 2).sum()) for ids, _ in frames)
        clocks = [(t, d) for topic, t, d in want if topic == '/clock']
        assert clocks and all(t == decode_stamp(d) for t, d in clocks)
    finally:
        rclpy.try_shutdown()


def test_tap_frames_are_stamped_as_the_publish_order(tmp_path):
    """bag/tap.py's frames (per-sample topics in arrays of their own, ordered ones with
    their counts) through the recorder's decode and batched write give the bag that
    the per-message path gives for the real publish order."""
    import io
    import queue
    from plate_saturation.bag.tap import decode_samples, read_frames, SampleTap
    from plate_saturation.nodes.transport import IntraProcessBus
    rclpy.init()
    try:
        names = ['/plant/gage_voltage', '/plant/modes/mode1/displacement',
                 '/estimator/frequency', '/clock', '/sensor/strain']
        sampled = [names[0], names[1], names[4]]
        rng = np.random.default_rng(3)
        sent, tick = [], 0
        for _ in range(600):                 # a step: the loop's topics, now and then more
            sent += [(names[0], rng.standard_normal()), (names[4], rng.standard_normal())]
            if rng.random() < 0.25:
                sent.append((names[1], rng.standard_normal()))
            if rng.random() < 0.05:
                tick += 5_000_000
                sent.append(('/clock', float(tick)))
            if rng.random() < 0.03:
                sent.append((names[2], rng.standard_normal()))
        stream = io.BytesIO()
        tap = SampleTap(stream, names, sampled=sampled, batch=97)
        bus = IntraProcessBus()
        tap.install(bus)
        for topic, value in sent:
            bus.deliver(topic, value)
        tap.flush()
        stream.seek(0)
        frames = queue.Queue()
        read_frames(stream, frames)
        bags = []
        for mode in ('tapped', 'single'):
            rec = BagRecorder(tmp_path / mode, topics=[], sample_rate=2000.0,
                              sample_topics=[names[0], names[1] + ':4', names[4]],
                              start_time=0.0, flush_interval=0.0)
            for name in names:
                rec.add_tapped(name)
            if mode == 'tapped':
                while (frame := frames.get_nowait()) is not None:
                    write_tapped(rec, names, *decode_samples(frame[1]))
            else:
                for topic, value in sent:
                    rec.write_value(topic, value)
            counts = dict(rec.counts)
            rec.close()
            rec.destroy_node()
            bags.append((tmp_path / mode, counts))
        (a, ca), (b, cb) = bags
        assert ca == cb and ca[names[2]] > 5 and ca['/clock'] > 5
        with Reader(a) as ra, Reader(b) as rb:
            got = sorted((c.topic, t, bytes(d)) for c, t, d in ra.messages())
            want = sorted((c.topic, t, bytes(d)) for c, t, d in rb.messages())
        assert got == want
    finally:
        rclpy.try_shutdown()
