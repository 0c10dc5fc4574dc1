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
"""The recorder as ``plate-saturation run`` drives it: a process of its own."""

import json
import select
import signal
import subprocess
import sys
import time

from ..bag.recorder import sample_topic
from ..bag.tap import widen_pipe, write_frame
from ..nodes.lifetime import parent_death_preexec

__all__ = ['RecorderProcess']


class RecorderProcess:
    """The recorder subprocess (:mod:`plate_saturation.bag.record`), driven over its
    ``--control`` JSON lines and frames."""

    def __init__(self, bag, storage, sample_rate, sample_topics, env, tap=(), own=(),
                 sources=None, source_topics=()):
        cmd = [sys.executable, '-m', 'plate_saturation.bag.record', '-o', str(bag),
               '-s', storage, '--control', '--sample-rate', str(sample_rate),
               '--sample-topics', *sample_topics, '--start-time', '0.0']
        if own:
            cmd += ['--own-pids', *[str(int(p)) for p in own]]
        if tap:
            cmd += ['--tap', *tap]
        if sources is not None:
            # recording at the source: the nodes' files, not a DDS delivery per sample
            cmd += ['--sources', str(sources), '--source-topics', *source_topics]
        self.tap_topics = list(tap)
        # the topics the recorder stamps by their message number (TOPIC:D: every D-th
        # sample), which the tap may batch per topic (bag/tap.py)
        self.stamped_topics = ([sample_topic(t)[0] for t in sample_topics]
                               if sample_rate else [])
        # unbuffered: select() on stdout must see every event line
        # SIGTERM when the launcher dies, even by SIGKILL (i18-faults: no recorder outlives
        # its run; the recorder closes the bag on it)
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     env=env, start_new_session=True, bufsize=0,
                                     preexec_fn=parent_death_preexec())
        widen_pipe(self.proc.stdin)
        self.subscribed = set()
        self.closed = None
        self.finishing = False

    def poll_events(self, timeout=0.0):
        while True:
            ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
            if not ready:
                return
            line = self.proc.stdout.readline()
            if not line:
                return
            event = json.loads(line)
            if event['event'] == 'subscribed':
                self.subscribed = set(event['topics'])
            elif event['event'] == 'closed':
                self.closed = event
                return
            timeout = 0.0

    def add_own(self, pids) -> None:
        """More processes of the run (respawned nodes): their writers are recorded."""
        self._send({'own': [int(p) for p in pids]})

    def lockstep(self, sample: int) -> None:
        """The loop is in lockstep again from ``sample`` on (exact stamps after a gap)."""
        self._send({'lockstep': int(sample)})

    def resume(self, sample: int, wall_ns: int) -> None:
        """The plant resumes from its checkpoint at ``sample``; what its writers (and the
        answers to them) send from ``wall_ns`` on is the resumed run."""
        self._send({'resume': {'sample': int(sample), 'wall_ns': int(wall_ns)}})

    def _send(self, request) -> None:
        try:
            write_frame(self.proc.stdin, b'J', json.dumps(request).encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, ValueError, OSError):
            pass

    def finish(self, expect, timeout=60.0, idle=None):
        """Ask for the expected counts, wait for the bag to close.

        ``idle(seconds)`` keeps the caller's executor turning meanwhile.
        """
        self.finishing = True
        self._send({'expect': expect, 'timeout': timeout})
        end = time.monotonic() + timeout + 10.0
        while self.closed is None and time.monotonic() < end and self.proc.poll() is None:
            self.poll_events(0.05 if idle else 0.2)
            if idle is not None:
                try:
                    idle(0.05)
                except Exception:      # a node process ended: keep waiting for the bag
                    idle = None
        self.poll_events(0.0)
        self.stop()
        return self.closed

    @property
    def failed(self):
        """``disk_full`` or ``write_error`` when the recorder stopped because it could
        not write its bag (exit status :data:`~plate_saturation.bag.record.WRITE_FAILED`),
        else None."""
        return (self.closed or {}).get('failed')

    def stop(self):
        """Close the bag and end the recorder. Without :meth:`finish` first (the run
        failed) the recorder sees the end of its input and marks the bag aborted."""
        if self.proc.poll() is None and not self.finishing:
            try:
                self.proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                pass
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.closed is None and self.proc.stdout:
            for line in self.proc.stdout.read().splitlines():
                try:
                    event = json.loads(line)
                except ValueError:
                    continue
                if event.get('event') == 'closed':
                    self.closed = event
