"""Shared fixtures: the repository's folders, and scenario files written into temporary folders."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
NETWORKS = ROOT / "networks"

# a small valid scenario: the ego at 10 m/s from 20 m on urban_straight, a bicyclist 20 m ahead in its lane
MINIMAL_SCENARIO = """
network = "urban_straight"
duration_s = 2.0
dt_s = 0.01
controllers = ["hoclf", "hoclf-hocbf"]
[ego]
route = ["E0"]
lane = 2
depart_pos_m = 20.0
speed_mps = 10.0
[[actors]]
id = "bike"
route = ["E0"]
lane = 2
depart_pos_m = 40.0
speed_mps = 4.0
"""


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A temporary project folder with copies of networks/ and scenarios/ (tests may edit them)."""
    shutil.copytree(NETWORKS, tmp_path / "networks")
    shutil.copytree(SCENARIOS, tmp_path / "scenarios")
    return tmp_path
