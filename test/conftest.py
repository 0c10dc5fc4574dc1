# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Test isolation: DDS stays on this machine, each session in its own domain."""

import os
import random

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
if 'PLATE_SATURATION_TEST_DOMAIN' not in os.environ:
    # one domain per test session; child processes inherit it
    os.environ['PLATE_SATURATION_TEST_DOMAIN'] = str(
        1 + (os.getpid() + random.SystemRandom().randint(0, 100)) % 101)
os.environ['ROS_DOMAIN_ID'] = os.environ['PLATE_SATURATION_TEST_DOMAIN']
os.environ.setdefault('MPLBACKEND', 'Agg')
