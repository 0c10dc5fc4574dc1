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
    assert len(nodes) >= 5


def test_graph_of_every_config():
    """What the launch files start, checked without launch_ros."""
    import yaml
    from plate_saturation.graph import graph_specs
    for path in (ROOT / 'config').glob('*.yaml'):
        specs = graph_specs(yaml.safe_load(path.read_text()))
        exes = {s.exe for s in specs}
        assert exes == {'plant', 'sensor_filter', 'frequency_estimator',
                        'saturation_controller', 'actuator_driver'}, path.name
    two = graph_specs(yaml.safe_load((ROOT / 'config' / 'two_modes.yaml').read_text()))
    ctrl = [s for s in two if s.exe == 'saturation_controller']
    assert [s.namespace for s in ctrl] == ['/mode1', '/mode2']
    assert all('sensor/feedback:=/sensor/feedback' in s.remaps for s in ctrl)
    drivers = [s for s in two if s.exe == 'actuator_driver']
    assert all(s.remaps == () for s in drivers)
