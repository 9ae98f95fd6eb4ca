"""Shared fixtures: the bundled problem files."""

import os
from pathlib import Path

import pytest
from hypothesis import settings

# CI runs the property tests with a fixed seed sequence (reproducible); locally they explore
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


@pytest.fixture
def problems_dir():
    return PROBLEMS


def problem_path(name: str) -> Path:
    """Path of a bundled problem file."""
    return PROBLEMS / name
