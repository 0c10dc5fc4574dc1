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
"""Many Float64 messages of one topic written at once: the recorder's fast path.

A composed graph runs at 15,000-17,000 samples per second and hands the recorder
about nine Float64 messages per sample through its tap (:mod:`.tap`). rosbags writes
a message in about 10 us of Python (a record built field by field, a list scan for the
connection), which made the recorder the run's bottleneck. :func:`write_float64s`
writes the same MCAP Message records (op 0x05: channel id, sequence 0, log and
publish time, the CDR bytes) for a whole batch with numpy into rosbags' open chunk,
with its message index, statistics and chunk size rule; in sqlite3 it adds the rows
rosbags would add. ``test/ros/bag_batch_test.py`` checks the file against rosbags' own
per-message path, byte for byte. :func:`write_tapped` takes a tap frame (topic ids and
values in publish order) and stamps it as the per-message path does
(:class:`~plate_saturation.bag.recorder.BagRecorder`: message n of a per-sample topic
at ``anchor + n * D / sample_rate``, any other message at the latest sample time
before it).
"""

from io import BytesIO
import struct

import numpy as np

from ..wire import CDR_HEADER, FLOAT64

__all__ = ['write_float64s', 'write_tapped', 'close_chunk', 'RECORD']

_HEAD = np.frombuffer(CDR_HEADER, dtype='V4')[0]
RECORD = np.dtype([('op', 'u1'), ('length', '<u8'), ('channel', '<u2'), ('sequence', '<u4'),
                   ('log_time', '<u8'), ('publish_time', '<u8'), ('cdr', 'V4'),
                   ('value', '<f8')])
"""One MCAP Message record of a Float64 (43 bytes, packed)."""
_BODY = RECORD.itemsize - 9          # what the record's length field counts


def write_float64s(writer, connection, stamps, values) -> None:
    """Write Float64 messages ``values`` (float64) at ``stamps`` (ns, int64) on ``connection``.

    ``writer`` is a :class:`~plate_saturation.bag.writer.CheckpointWriter`; the result is
    what as many ``writer.write(connection, stamp, cdr)`` calls give.
    """
    stamps = np.asarray(stamps, dtype=np.int64)
    values = np.asarray(values, dtype=np.float64)
    n = len(values)
    if n == 0:
        return
    bag = writer.writer
    storage = bag.storage
    lo, hi = int(stamps.min()), int(stamps.max())
    bag.counts[connection.id] += n              # what rosbags' Writer.write keeps
    bag.min_timestamp = min(lo, bag.min_timestamp)
    bag.max_timestamp = max(hi, bag.max_timestamp)
    chunk = getattr(storage, 'chunk', None)
    if chunk is None:
        # sqlite3 (or anything else): one row per message, as the library's write adds
        for stamp, value in zip(stamps.tolist(), values.tolist()):
            storage.write(connection, stamp, FLOAT64.pack(CDR_HEADER, value))
        return
    cid = connection.id
    records = np.empty(n, dtype=RECORD)
    records['op'] = 0x05
    records['length'] = _BODY
    records['channel'] = cid
    records['sequence'] = 0
    records['log_time'] = stamps
    records['publish_time'] = stamps
    records['cdr'] = _HEAD
    records['value'] = values
    storage.message_start_time = min(lo, storage.message_start_time)
    storage.message_end_time = max(hi, storage.message_end_time)
    storage.channel_stats[cid] += n
    chunk.message_start_time = min(lo, chunk.message_start_time)
    chunk.message_end_time = max(hi, chunk.message_end_time)
    start = chunk.bio.tell()
    entries = np.empty((n, 2), dtype='<u8')         # the message index: (log time, offset)
    entries[:, 0] = stamps
    entries[:, 1] = start + RECORD.itemsize * np.arange(n, dtype=np.int64)
    if 'close_chunk' in vars(storage):
        # this module's close_chunk (bound by CheckpointWriter) takes an array whole
        chunk.msgs[cid].append(entries)
    else:
        chunk.msgs[cid].extend(map(tuple, entries.tolist()))
    chunk.bio.write(records.tobytes())
    if chunk.bio.tell() > 2 ** 20:
        storage.close_chunk()


def _index_entries(msgs):
    """A channel's message index as one uint64 array (log time, offset, ...), from what
    the chunk holds: rosbags' (log time, offset) tuples, one per message it wrote, and
    :func:`write_float64s`' (n, 2) arrays, in the order they were written."""
    parts, run = [], []
    for entry in msgs:
        if isinstance(entry, tuple):
            run.append(entry)
            continue
        if run:
            parts.append(np.array(run, dtype='<u8'))
            run = []
        parts.append(entry)
    if run:
        parts.append(np.array(run, dtype='<u8'))
    if not parts:
        return np.empty(0, dtype='<u8')
    return np.concatenate(parts).reshape(-1)


def close_chunk(storage) -> None:
    """rosbags' ``McapWriter.close_chunk`` with the message indexes written by numpy.

    The same bytes (``test/ros/bag_batch_test.py`` checks them against the library's
    own method): the Chunk record (op 0x06), one MessageIndex record (op 0x07) per
    channel of the chunk, in the order the library keeps them, and the ChunkIndex the
    summary section gets at the close. The library writes two uint64 per message with
    a Python call each, about a quarter of the recorder's time at 20,000 samples/s;
    here a channel's index is one array, and a batch of :func:`write_float64s` keeps
    its entries as an array from the start (no tuple per message). Bound in place of
    the method by :class:`~plate_saturation.bag.writer.CheckpointWriter`.
    """
    chunk = storage.chunk
    body = chunk.bio.getvalue()
    compressed = storage.compressor(body)
    name = storage.compression.encode()
    rec = (struct.pack('<QQQI', chunk.message_start_time, chunk.message_end_time,
                       len(body), 0)
           + struct.pack('<I', len(name)) + name + struct.pack('<Q', len(compressed)))
    bio = storage.bio
    chunk_start = bio.tell()
    bio.write(struct.pack('<BQ', 0x06, len(rec) + len(compressed)))
    bio.write(rec)
    bio.write(compressed)
    chunk_end = bio.tell()
    offsets = []
    for cid, msgs in chunk.msgs.items():
        offsets.append((cid, bio.tell()))
        index = _index_entries(msgs)
        bio.write(struct.pack('<BQHI', 0x07, 6 + 8 * len(index), cid, 8 * len(index)))
        bio.write(index.tobytes())
    out = BytesIO()
    out.write(struct.pack('<QQQQI', chunk.message_start_time, chunk.message_end_time,
                          chunk_start, chunk_end - chunk_start, len(offsets) * 10))
    for cid, offset in offsets:
        out.write(struct.pack('<HQ', cid, offset))
    out.write(struct.pack('<Q', bio.tell() - chunk_end))
    out.write(struct.pack('<I', len(name)) + name)
    out.write(struct.pack('<QQ', len(compressed), len(body)))
    storage.chunks.append(out)
    storage.chunk = type(chunk)(2 ** 63 - 1, 0, BytesIO(), type(chunk.msgs)(list))


def write_tapped(recorder, names, ids, values) -> None:
    """Record one tap frame: message i is ``values[i]`` on topic ``names[ids[i]]``.

    Per-sample topics are stamped by their message number, as
    :class:`~plate_saturation.bag.recorder.BagRecorder` stamps tapped samples; any
    other tapped topic (an event such as ``estimator/frequency``) at the latest
    per-sample stamp before it in the frame (or in earlier frames).
    """
    ids = np.asarray(ids, dtype=np.int64)
    values = np.asarray(values, dtype=np.float64)
    if len(ids) == 0:
        return
    stamps = np.full(len(ids), -1, dtype=np.int64)
    samples = []
    clock = names.index('/clock') if '/clock' in names else -1
    if clock >= 0:
        ticks = ids == clock
        # /clock (tapped as its nanoseconds) is stamped by itself, in publish order
        stamps[ticks] = values[ticks].astype(np.int64)
    for i in np.unique(ids).tolist():
        name = names[i]
        if i == clock or not recorder.stamps_by_index(name):
            continue
        where = np.flatnonzero(ids == i)
        stamps[where] = recorder.next_stamps(name, len(where))
        samples.append((name, where))
    now = recorder.tap_now()
    if clock >= 0:
        for j in np.flatnonzero(ids == clock).tolist():
            recorder.write_value('/clock', values[j])
    if (stamps < 0).any():
        # every other message: the latest sample (or clock) stamp before it (tap order)
        before = np.maximum.accumulate(np.maximum(stamps, now))
        earlier = np.concatenate(([now], before[:-1]))
        for j in np.flatnonzero(stamps < 0).tolist():
            recorder.write_at(names[ids[j]], int(earlier[j]), values[j])
    for name, where in samples:
        recorder.write_batch(name, stamps[where], values[where])
    recorder.set_tap_now(max(now, int(stamps.max())))


class BatchWrites:
    """The recorder's writes of many messages at once and at given stamps (a mixin of
    :class:`~plate_saturation.bag.recorder.BagRecorder`): the batched tap of a composed
    graph (:func:`write_tapped`) and the source merger (bag/sources.py). It uses the
    recorder's writer, connections, counts, end times and per-topic stamp state.
    """

    def stamps_by_index(self, name: str) -> bool:
        """Whether tapped ``name`` is stamped by its message number (a per-sample topic)."""
        return bool(self.sample_rate) and name in self.sample_topics

    def next_stamps(self, name: str, count: int):
        """The stamps (ns, int64 array) of the next ``count`` messages of per-sample
        ``name``, as :meth:`write_value` would give them one by one; advances its count."""
        n0 = self._index[name]
        if n0 == 0:
            self._anchor[name] = self._first_anchor(name, self._tap_now[0], True)
            self._origin[name] = self._anchor[name]
        period_ns = self.decimation[name] * 1e9 / self.sample_rate
        n = np.arange(n0, n0 + count, dtype=np.int64)
        self._index[name] = n0 + count
        self._have[name] = n0 + count
        return self._anchor[name] + np.rint(n * period_ns).astype(np.int64)

    def tap_now(self) -> int:
        """The latest stamp of a tapped per-sample message (ns)."""
        return self._tap_now[0]

    def set_tap_now(self, stamp: int) -> None:
        """Advance the tapped messages' latest stamp."""
        if stamp > self._tap_now[0]:
            self._tap_now[0] = int(stamp)

    def write_at(self, name: str, stamp: int, value: float) -> None:
        """Record one Float64 value of tapped ``name`` at ``stamp`` ns (``/clock``: at its
        own nanoseconds, as :meth:`write_value` does)."""
        if name == '/clock':
            self.write_value(name, value)
            return
        self._write(self.connections[name], int(stamp), FLOAT64.pack(CDR_HEADER, value))
        self.counts[name] += 1

    def write_batch(self, name: str, stamps, values) -> None:
        """Record Float64 ``values`` of ``name`` at ``stamps`` (ns) at once
        (:func:`~plate_saturation.bag.batch.write_float64s`): the tap's per-sample
        topics and the source files' samples."""
        if len(values) == 0:
            return
        write_float64s(self.writer, self.connections[name], stamps, values)
        self.counts[name] = self.counts.get(name, 0) + len(values)
        last = int(np.max(stamps))
        if last > self.end_ns.get(name, -1):
            self.end_ns[name] = last

    def write_raw(self, name: str, stamp: int, raw) -> None:
        """Record one message of ``name`` (its CDR bytes) at ``stamp`` ns."""
        self._write(self.connections[name], int(stamp), raw)
        self.counts[name] = self.counts.get(name, 0) + 1
