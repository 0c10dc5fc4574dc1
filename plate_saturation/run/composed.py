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
"""The composed arrangement: every node in this process, on one EventsExecutor."""

import time

import rclpy
from rclpy.experimental import EventsExecutor

from ..bag.tap import SampleTap
from ..graph.composition import create_nodes
from ..nodes.plant_guard import PLANT_DIVERGED
from ..nodes.transport import IntraProcessBus, SamplePublisher
from .monitoring import LogWatch
from .runner import Runner
from .spinning import Spinner

__all__ = ['ComposedRunner']


class ComposedRunner(Runner):
    """The five nodes in this process on one EventsExecutor.

    With a ``tap_recorder`` the nodes share an intra-process bus and the
    loop topics are recorded through its tap (no DDS copy per sample);
    without, every hop and the recording go through DDS.
    """

    def __init__(self, params_file, env, log, intra_process=True, specs=None):
        self.params_file = params_file
        self.log = log
        self.specs = specs
        self.nodes = {}
        self.intra_process = intra_process
        self.bus = None
        self.tap = None
        self.context = None
        self.executor = None
        self.monitor = None
        self.spinner = None

    def start(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.bus = IntraProcessBus() if self.intra_process else None
        self.nodes = create_nodes(self.context, self.params_file,
                                  intra_process=self.bus is not None, bus=self.bus,
                                  specs=self.specs)
        self.executor = EventsExecutor(context=self.context)
        for node in self.nodes.values():
            self.executor.add_node(node)
        self.monitor = rclpy.create_node('run_monitor', context=self.context)
        self.watch = LogWatch(self.monitor)
        self.executor.add_node(self.monitor)
        self.plant = self.nodes['plant']
        self.spinner = Spinner(self.executor, self.monitor, until=self.plant.done_future)

    def spin(self, seconds):
        self.spinner.spin(seconds)
        self.flush()                    # what the tap holds reaches the bag every spin

    def wake(self):
        self.stopping = True
        if self.spinner is not None:
            self.spinner.wake()

    def wait_nodes(self, deadline):
        pass

    def attach_tap(self, recorder):
        self.tap = SampleTap(recorder.proc.stdin, recorder.tap_topics,
                             sampled=recorder.stamped_topics)
        self.tap.install(self.bus)

    def _publishers(self):
        for node in self.nodes.values():
            for value in vars(node).values():
                for pub in value if isinstance(value, (list, tuple)) else (value,):
                    if isinstance(pub, SamplePublisher):
                        yield pub

    def wait_matched(self, deadline, recorder=True):
        if self.bus is not None:
            return          # bus links exist from construction; the tap records
        # each loop publisher: its in-graph subscribers plus the recorder
        need = {}
        for pub in self._publishers():
            local = sum(1 for node in self.nodes.values()
                        for sub in node.subscriptions if sub.topic_name == pub.topic)
            need[pub.topic] = local + (1 if recorder else 0)
        while True:
            missing = [p.topic for p in self._publishers()
                       if p.pub.get_subscription_count() < need[p.topic]]
            if not missing:
                return
            if time.monotonic() > deadline:
                raise RuntimeError('loop not connected: ' + ', '.join(missing))
            self.check_stopping()
            self.spin(0.05)

    def start_plant(self):
        self.plant.start()

    def done(self):
        return self.plant.done

    def sim_time(self):
        return self.plant.plant.t

    def published(self):
        return {p.topic: p.count for p in self._publishers()}

    def plant_death(self):
        diverged = self.plant.guard.diverged if self.nodes else None
        if diverged is None:
            return None
        return {'t_s': diverged['t_s'], 'exit_code': PLANT_DIVERGED, 'how': 'diverged',
                'reason': diverged['reason']}

    def parameters(self):
        out = {}
        for node in self.nodes.values():
            names = sorted(node._parameters)
            out[node.get_fully_qualified_name()] = {
                n: node.get_parameter(n).value for n in names}
        return out

    def flush(self):
        if self.tap is not None:
            self.tap.flush()

    def stop(self):
        self.flush()
        for node in list(self.nodes.values()) + [self.monitor]:
            if node is None:
                continue
            if self.executor is not None:
                self.executor.remove_node(node)
            node.destroy_node()
        self.nodes = {}
        self.monitor = None
        if self.context is not None:
            rclpy.try_shutdown(context=self.context)
