# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Test isolation: DDS stays on this machine, each session in a domain of its own.

The session claims a free ROS domain with the same lock files `plate-saturation
run` uses, so a test session, a demo and another session on this machine never
meet; child processes inherit ROS_DOMAIN_ID.
"""

import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('MPLBACKEND', 'Agg')
if 'PLATE_SATURATION_TEST_DOMAIN' not in os.environ:
    from plate_saturation.launcher import _claim_domain
    os.environ['PLATE_SATURATION_TEST_DOMAIN'] = str(_claim_domain())
os.environ['ROS_DOMAIN_ID'] = os.environ['PLATE_SATURATION_TEST_DOMAIN']
# the participant profile runs use (2 s discovery lease: a killed node's readers go fast)
from plate_saturation.launcher import FASTDDS_PROFILE  # noqa: E402
os.environ.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', str(FASTDDS_PROFILE))
