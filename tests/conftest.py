"""Shared fixtures: the repository's folders, and scenario files written into temporary folders."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
NETWORKS = ROOT / "networks"


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A temporary project folder with copies of networks/ and scenarios/ (tests may edit them)."""
    shutil.copytree(NETWORKS, tmp_path / "networks")
    shutil.copytree(SCENARIOS, tmp_path / "scenarios")
    return tmp_path
