# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""launch/*.launch.py: one launch file per experiment config, for ros2 launch."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_config_has_a_launch_file():
    configs = {p.stem for p in (ROOT / 'config').glob('*.yaml')}
    launches = {p.name[:-len('.launch.py')] for p in (ROOT / 'launch').glob('*.launch.py')}
    assert configs <= launches


@pytest.mark.parametrize('path', sorted((ROOT / 'launch').glob('*.launch.py')),
                         ids=lambda p: p.name)
def test_launch_description_starts_the_five_nodes(path):
    pytest.importorskip('launch_ros', reason='launch_ros is not on PyPI; full ROS 2 only')
    spec = importlib.util.spec_from_file_location('launch_under_test', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from launch_ros.actions import Node
    nodes = [a for a in module.generate_launch_description().entities if isinstance(a, Node)]
    assert len(nodes) == 5
