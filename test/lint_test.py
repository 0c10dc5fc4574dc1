# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Style and licence checks in the ament spirit (ament_flake8, ament_copyright)."""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ['plate_saturation', 'test', 'benchmarks', 'studies', 'launch', 'setup.py']


def _python_files():
    files = [ROOT / 'setup.py']
    for d in SOURCES[:-1]:
        files += sorted((ROOT / d).rglob('*.py'))
    files += sorted((ROOT / 'scripts').iterdir())
    return files


def test_flake8():
    pytest.importorskip('flake8')
    proc = subprocess.run([sys.executable, '-m', 'flake8', *SOURCES], cwd=ROOT,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_source_file_carries_the_apache_header():
    missing = [str(p.relative_to(ROOT)) for p in _python_files()
               if 'Licensed under the Apache License, Version 2.0'
               not in p.read_text()[:1200]]
    assert missing == []
