# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""nodes/params.py: a node on an intra-process bus keeps simulated time from the bus alone.

The plant hands its time to every node on the bus as it publishes ``/clock``; the
TimeSource's own ``/clock`` subscription over DDS would apply the same ticks again,
late, and cost the composed loop a DDS delivery per node (docs/performance.md, section 7).
"""

from plate_saturation.nodes.sensor_filter_node import SensorFilterNode
from plate_saturation.nodes.transport import IntraProcessBus
import pytest
import rclpy
from rclpy.parameter import Parameter


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def _clock_subscriptions(node):
    return [s for s in node.subscriptions if s.topic_name == '/clock']


def test_a_bus_node_follows_the_bus_clock_without_a_dds_subscription(context):
    bus = IntraProcessBus()
    node = SensorFilterNode(context=context, intra_process_bus=bus,
                            parameter_overrides=[Parameter('use_sim_time', value=True)])
    try:
        assert _clock_subscriptions(node) == []
        bus.deliver('/clock', 1_234_500_000)
        assert node.get_clock().now().nanoseconds == 1_234_500_000
        # use_sim_time off and on again: the TimeSource subscribes again, and is undone
        for value in (False, True):
            assert node.set_parameters([Parameter('use_sim_time', value=value)])[0].successful
        assert _clock_subscriptions(node) == []
        assert node.get_clock().ros_time_is_active
        bus.deliver('/clock', 2_000_000_000)
        assert node.get_clock().now().nanoseconds == 2_000_000_000
    finally:
        node.destroy_node()


def test_a_node_off_the_bus_keeps_its_dds_clock(context):
    node = SensorFilterNode(context=context,
                            parameter_overrides=[Parameter('use_sim_time', value=True)])
    try:
        assert len(_clock_subscriptions(node)) == 1
    finally:
        node.destroy_node()
