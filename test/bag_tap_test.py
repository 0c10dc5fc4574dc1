# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""bag/tap.py: the composed graph's tap and its frames, without a ROS graph.

A per-sample topic is kept in an array of its own and an ordered one (``/clock``, an
event) with the counts of each per-sample topic before it; the recorder rebuilds an
order from that (``interleave``). What must survive is what the recorder's stamps
depend on: each topic's sequence, and which messages precede each ordered message.
"""

import io
import os
import queue

import numpy as np
from plate_saturation.bag.tap import (decode_samples, interleave, read_frames, sample_count,
                                      SampleTap, TAP_PIPE_BYTES, widen_pipe)
from plate_saturation.nodes.transport import IntraProcessBus
import pytest

TOPICS = ['/plant/gage_voltage', '/clock', '/sensor/strain', '/estimator/frequency',
          '/plant/modes/mode1/displacement']
SAMPLED = ['/plant/gage_voltage', '/sensor/strain', '/plant/modes/mode1/displacement']
ORDERED = [t for t in TOPICS if t not in SAMPLED]


def _tapped(stream, sampled=SAMPLED, batch=64):
    """A tap installed on a bus; what publishes a value on it (as a node does)."""
    tap = SampleTap(stream, TOPICS, sampled=sampled, batch=batch)
    bus = IntraProcessBus()
    tap.install(bus)
    return tap, bus.deliver


def _publish(seed, n):
    """A random publish sequence: (topic, value), the per-sample topics most often."""
    rng = np.random.default_rng(seed)
    weights = np.array([8, 1, 8, 1, 2], dtype=float)
    picks = rng.choice(len(TOPICS), size=n, p=weights / weights.sum())
    return [(TOPICS[i], float(k)) for k, i in enumerate(picks)]


def _frames(stream):
    stream.seek(0)
    frames = queue.Queue()
    read_frames(stream, frames)
    out = []
    while True:
        frame = frames.get_nowait()
        if frame is None:
            return out
        out.append(frame)


def _decoded(frames):
    got = []
    for kind, payload in frames:
        assert kind == b'S'
        ids, vals = decode_samples(payload)
        assert sample_count(payload) == len(ids) == len(vals)
        got += [(TOPICS[i], v) for i, v in zip(ids.tolist(), vals.tolist())]
    return got


def _before(sequence):
    """Each ordered message with the number of each per-sample topic's messages before
    it: what its stamp depends on."""
    counts = dict.fromkeys(SAMPLED, 0)
    out = []
    for topic, value in sequence:
        if topic in SAMPLED:
            counts[topic] += 1
        else:
            out.append((topic, value, tuple(counts.values())))
    return out


@pytest.mark.parametrize('batch', [7, 64, 100_000])
def test_frames_keep_each_topic_and_what_precedes_each_ordered_message(batch):
    sent = _publish(1, 3000)
    stream = io.BytesIO()
    tap, publish = _tapped(stream, batch=batch)
    for k, (topic, value) in enumerate(sent):
        publish(topic, value)
        if k % 997 == 0:
            tap.flush()               # the runner's flush after a spin, mid-frame
    publish('/not/tapped', 1.0)       # ignored
    tap.flush()
    frames = _frames(stream)
    got = _decoded(frames)
    assert len(got) == len(sent)
    for topic in TOPICS:
        assert [v for t, v in got if t == topic] == [v for t, v in sent if t == topic]
    assert _before(got) == _before(sent)
    # a frame goes at the first ordered message once ``batch`` are held, and at a flush
    sizes, held = [], 0
    for k, (topic, _) in enumerate(sent):
        held += 1
        if (topic in ORDERED and held >= batch) or k % 997 == 0:
            sizes.append(held)
            held = 0
    sizes.append(held)
    assert [sample_count(p) for _, p in frames] == sizes


def test_a_frame_goes_at_the_first_ordered_message_once_the_batch_is_held():
    stream = io.BytesIO()
    tap, publish = _tapped(stream, batch=10)
    for k in range(12):
        publish('/sensor/strain', float(k))
    assert stream.tell() == 0 and tap.held() == 12      # per-sample values never send
    publish('/clock', 5e6)
    assert tap.held() == 0
    ((kind, payload),) = _frames(stream)
    ids, vals = decode_samples(payload)
    assert [TOPICS[i] for i in ids.tolist()] == ['/sensor/strain'] * 12 + ['/clock']
    assert vals.tolist() == [float(k) for k in range(12)] + [5e6]


def test_interleave_puts_ordered_messages_after_exactly_their_counts():
    # two per-sample topics (ids 0 and 2), three ordered messages (ids 1 and 3)
    ids, vals = interleave(sampled=[0, 2], counts=[3, 2], ord_id=[1, 3, 1],
                           ord_val=[10.0, 20.0, 30.0],
                           before=np.array([[0, 0], [2, 1], [2, 1]]),
                           values=[0.0, 0.1, 0.2, 2.0, 2.1])
    assert ids.tolist() == [1, 0, 0, 2, 3, 1, 0, 2]
    assert vals.tolist() == [10.0, 0.0, 0.1, 2.0, 20.0, 30.0, 0.2, 2.1]


def test_everything_per_sample_or_everything_ordered():
    sent = _publish(2, 500)
    for sampled in ([], TOPICS):
        stream = io.BytesIO()
        tap, publish = _tapped(stream, sampled=sampled, batch=50)
        for topic, value in sent:
            publish(topic, value)
        tap.flush()
        got = _decoded(_frames(stream))
        if not sampled:
            assert got == sent          # all ordered: the publish order itself
        else:
            for topic in TOPICS:
                assert [v for t, v in got if t == topic] == [v for t, v in sent if t == topic]


class _Closed(io.RawIOBase):
    def writable(self):
        return True

    def write(self, data):
        raise BrokenPipeError


def test_a_recorder_gone_makes_the_tap_drop_without_raising():
    tap, publish = _tapped(_Closed(), batch=4)
    for k in range(20):
        publish('/sensor/strain', float(k))
        publish('/clock', float(k))        # frames are attempted here
    assert tap.gone and tap.held() <= 8
    tap.flush()
    assert tap.held() == 0


def test_the_pipe_to_the_recorder_is_widened():
    if not hasattr(__import__('fcntl'), 'F_SETPIPE_SZ'):
        pytest.skip('no F_SETPIPE_SZ here')
    limit = int(open('/proc/sys/fs/pipe-max-size').read())
    r, w = os.pipe()
    try:
        with os.fdopen(w, 'wb', buffering=0) as stream:
            assert widen_pipe(stream) == min(TAP_PIPE_BYTES, limit)
    finally:
        os.close(r)
