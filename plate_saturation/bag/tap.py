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
"""The pipe between ``plate-saturation run`` and its recorder process.

Binary frames (:func:`write_frame`: one byte of kind, a uint32 length, the
payload) on the recorder's stdin: ``S`` frames carry samples of the tapped
topics of a composed graph (:class:`SampleTap`; :func:`decode_samples` gives
them back as topic ids and values in an order stamped as the publish order),
``J`` frames JSON requests (``{"expect": {topic: count}, "timeout": s}``).

An ``S`` frame's payload, little-endian: uint16 T (per-sample topics), uint32 K
(ordered messages); T uint16 topic ids and T uint32 value counts; K uint16 topic
ids, K float64 values and K x T uint32 counts (ordered message k follows the
first ``counts[k, j]`` values of per-sample topic j); then the per-sample
topics' float64 values, topic after topic.
"""

import array
import struct

__all__ = ['TAP_BATCH', 'TAP_BACKLOG_FRAMES', 'TAP_PIPE_BYTES', 'widen_pipe',
           'write_frame', 'read_frames', 'decode_samples',
           'sample_count', 'interleave', 'SampleTap']

TAP_BATCH = 16384
"""Messages of a tap frame (it is sent at the first ordered message after that many):
about 75 ms of a composed mode-1 loop. The recorder's cost per frame is mostly fixed
(a numpy pass per topic), so larger frames cost it less per sample
(docs/performance.md, section 7)."""
TAP_BACKLOG_FRAMES = 16
"""Tap frames (about :data:`TAP_BATCH` messages each; at most a spin's worth, 0.2 s of
the loop) the recorder holds before the graph has to wait."""
TAP_PIPE_BYTES = 1 << 20
"""The size asked for the pipe to the recorder (Linux ``F_SETPIPE_SZ``; 1 MiB is the
unprivileged limit by default): several frames fit, so a frame written while the
recorder's reader thread waits for its GIL does not make the graph wait."""
_FRAME = struct.Struct('<cI')
_HEAD = struct.Struct('<HI')
if array.array('I').itemsize != 4:           # the payload's uint32 counts
    raise ImportError('array typecode I is not 32 bits here')


def widen_pipe(stream, size: int = TAP_PIPE_BYTES) -> int:
    """Ask for a pipe of ``size`` bytes (at most the system's ``pipe-max-size``) behind
    ``stream`` (Linux); the size it has, 0 where pipes have no size to ask for."""
    import fcntl
    if not hasattr(fcntl, 'F_SETPIPE_SZ'):
        return 0
    try:
        with open('/proc/sys/fs/pipe-max-size') as f:
            size = min(size, int(f.read()))
    except (OSError, ValueError):
        pass
    try:
        return fcntl.fcntl(stream.fileno(), fcntl.F_SETPIPE_SZ, size)
    except (OSError, ValueError):           # not a pipe, or the user's pipe quota is used
        try:
            return fcntl.fcntl(stream.fileno(), fcntl.F_GETPIPE_SZ)
        except (OSError, ValueError):
            return 0


def write_frame(stream, kind: bytes, payload: bytes) -> None:
    """One control frame to the recorder: kind b'J' (JSON) or b'S' (samples)."""
    stream.write(_FRAME.pack(kind, len(payload)))
    stream.write(payload)


def read_frames(stream, out_queue):
    """Put each frame of ``stream`` on ``out_queue`` as (kind, payload); None at its end."""
    while True:
        head = stream.read(_FRAME.size)
        if len(head) < _FRAME.size:
            out_queue.put(None)
            return
        kind, size = _FRAME.unpack(head)
        payload = stream.read(size)
        out_queue.put((kind, payload))


class SampleTap:
    """The composed graph's side of in-process recording.

    Installed on the graph's IntraProcessBus (:meth:`install`), it keeps every
    value of the chosen topics and ships them to the recorder process as b'S'
    frames, so the loop pays no DDS copy per sample.

    A per-sample topic (``sampled``: the recorder stamps its n-th message by its
    number, :meth:`~plate_saturation.bag.batch.BatchWrites.stamps_by_index`) costs
    the loop one ``array.append`` per sample: its values go to an array of their
    own. Every other tapped topic (``/clock``, an event such as
    ``estimator/frequency``) is *ordered*: each message is kept with the number of
    values of each per-sample topic published before it. That is all its stamp
    depends on (an ordered message is stamped after everything published before
    it, :func:`~plate_saturation.bag.batch.write_tapped`), and the recorder puts the
    frame back in such an order (:func:`interleave`). A frame is sent at the first
    ordered message once ``batch`` messages are held, and at each :meth:`flush`
    (the composed runner flushes after every spin of its executor).

    When the recorder process has ended (its disk filled up:
    :data:`~plate_saturation.bag.record.WRITE_FAILED`), the tap drops what it is
    given and sets :attr:`gone`; it never raises into the loop's callbacks. The run
    sees the recorder's exit and stops the loop (run/experiment.py).
    """

    def __init__(self, stream, topics, sampled=(), batch: int = TAP_BATCH):
        self.stream = stream
        self.topics = list(topics)
        sampled = set(sampled)
        self.batch = batch
        self.gone = False
        self._sampled = array.array('H', [i for i, t in enumerate(self.topics)
                                          if t in sampled])
        self._arrays = [array.array('d') for _ in self._sampled]
        self._ord_id = array.array('H')
        self._ord_val = array.array('d')
        self._ord_before = array.array('I')
        self.taps = {}
        for i, topic in enumerate(self.topics):
            if topic in sampled:
                self.taps[topic] = self._arrays[self._sampled.index(i)].append
            else:
                self.taps[topic] = self._ordered(i)

    def _ordered(self, i):
        """The tap of ordered topic ``i``: its value and the per-sample counts so far;
        a frame once ``batch`` messages are held."""
        arrays = self._arrays
        ids = self._ord_id
        put_id, put_val = ids.append, self._ord_val.append
        put_before = self._ord_before.extend
        batch = self.batch
        flush = self.flush

        def tap(value):
            before = tuple(map(len, arrays))
            put_id(i)
            put_val(value)
            put_before(before)
            if sum(before) + len(ids) >= batch:
                flush()
        return tap

    def install(self, bus) -> None:
        """Tap ``bus`` (an :class:`~plate_saturation.nodes.transport.IntraProcessBus`)."""
        bus.taps.update(self.taps)

    def held(self) -> int:
        """Messages held for the next frame."""
        return sum(map(len, self._arrays)) + len(self._ord_id)

    def payload(self) -> bytes:
        """The ``S`` frame's payload of what is held (the module's docstring)."""
        counts = array.array('I', map(len, self._arrays))
        return b''.join([_HEAD.pack(len(self._arrays), len(self._ord_id)),
                         self._sampled.tobytes(), counts.tobytes(), self._ord_id.tobytes(),
                         self._ord_val.tobytes(), self._ord_before.tobytes(),
                         *[a.tobytes() for a in self._arrays]])

    def flush(self):
        """Send what is held (dropped once the recorder has gone)."""
        if not self.held():
            return
        if not self.gone:
            try:
                write_frame(self.stream, b'S', self.payload())
                self.stream.flush()
            except (BrokenPipeError, ValueError):     # the recorder ended: nothing to feed
                self.gone = True
        for values in self._arrays:
            del values[:]
        del self._ord_id[:]
        del self._ord_val[:]
        del self._ord_before[:]


def _columns(payload: bytes):
    """The parts of an ``S`` payload: (sampled ids, counts, ordered ids, ordered values,
    counts before each ordered message (K x T), per-sample values), numpy arrays."""
    import numpy as np
    t, k = _HEAD.unpack_from(payload)
    at = _HEAD.size
    parts = []
    for dtype, n in (('<u2', t), ('<u4', t), ('<u2', k), ('<f8', k), ('<u4', k * t)):
        size = np.dtype(dtype).itemsize * n
        parts.append(np.frombuffer(payload, dtype=dtype, count=n, offset=at))
        at += size
    sampled, counts, ord_id, ord_val, before = parts
    values = np.frombuffer(payload, dtype='<f8', count=int(counts.sum()), offset=at)
    return sampled, counts, ord_id, ord_val, before.reshape(k, t), values


def sample_count(payload: bytes) -> int:
    """Messages in an ``S`` frame."""
    t, k = _HEAD.unpack_from(payload)
    counts = array.array('I')
    counts.frombytes(payload[_HEAD.size + 2 * t:_HEAD.size + 6 * t])
    return sum(counts) + k


def interleave(sampled, counts, ord_id, ord_val, before, values):
    """Topic ids and values of one frame, in an order stamped as the publish order.

    Per-sample topic ``sampled[j]`` has ``counts[j]`` values (``values``, topic after
    topic); ordered message k (topic ``ord_id[k]``, value ``ord_val[k]``) was
    published after the first ``before[k, j]`` values of each per-sample topic j.
    Each ordered message is put after exactly those, and the ordered messages keep
    their order, so each topic's sequence, and what precedes each ordered message,
    are the publish order's; between two ordered messages the per-sample values
    come topic after topic. Returns (uint16 ids, float64 values), numpy arrays.
    """
    import numpy as np
    k = len(ord_id)
    ids = np.repeat(np.asarray(sampled, dtype=np.uint16), counts)
    if k == 0:
        return ids, np.asarray(values, dtype=np.float64)
    # value m of topic j comes before every ordered message whose count exceeds m:
    # in segment s = the number of ordered messages it follows, keyed 2s; ordered k: 2k+1
    keys = [2 * np.arange(k, dtype=np.int64) + 1]
    for j, n in enumerate(np.asarray(counts).tolist()):
        if n:
            segment = np.searchsorted(before[:, j], np.arange(n), side='right')
            keys.append(2 * segment.astype(np.int64))
    order = np.argsort(np.concatenate(keys), kind='stable')
    all_ids = np.concatenate([np.asarray(ord_id, dtype=np.uint16), ids])[order]
    all_vals = np.concatenate([np.asarray(ord_val, dtype=np.float64),
                               np.asarray(values, dtype=np.float64)])[order]
    return all_ids, all_vals


def decode_samples(payload: bytes):
    """(topic ids, values) of an ``S`` frame's payload, as :class:`SampleTap` packs it,
    in an order stamped as the publish order (:func:`interleave`)."""
    return interleave(*_columns(payload))
