"""Shared fixtures: the bundled problem files."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


@pytest.fixture
def problems_dir():
    return PROBLEMS


def problem_path(name: str) -> Path:
    """Path of a bundled problem file."""
    return PROBLEMS / name
